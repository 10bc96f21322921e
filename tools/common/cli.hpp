#pragma once
// How every tool reads its command line (issue #23): one CLI11 table per tool (Debian's
// libcli11-dev), so that `--flag value` and `--flag=value`, `--help` on every tool and subcommand,
// and strict numbers (an error naming the flag, never atof's silent 0) come from one place and
// no tool hand-writes an argument loop. CLI11 rather than a table of our own: it already does
// subcommands, help text, ranges and sets of allowed values, and it is a Debian package.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>
#include <type_traits>
#include <string>

namespace actiond::tools {

// A number option's lower bound. The text is converted first (CLI11's strict conversion: "5x" and
// "" are errors), so a non-number is "expected a number", not a range message.
template <class T>
CLI::Validator at_least(T min) {
  const std::string bound = CLI::detail::to_string(min);
  return CLI::Validator(
      [min, bound](std::string& text) -> std::string {
        T v{};
        if (!CLI::detail::lexical_cast(text, v))
          return std::string(std::is_integral_v<T> ? "expected an integer" : "expected a number") + ", got '" +
                 text + "'";
        return v < min ? "must be at least " + bound + ", got " + text : std::string();
      },
      ">=" + bound);
}

// Parses argv into `app`. Returns an exit code when the tool should stop now (0 after --help, 2
// after an argument error, printed as "NAME: what was wrong"), or nullopt to go on.
inline std::optional<int> parse_args(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    // The help of the subcommand that failed, when there is one, is the useful one.
    const CLI::App* failed = &app;
    for (const CLI::App* sub : app.get_subcommands()) failed = sub;
    std::fprintf(stderr, "%s: %s\nrun '%s --help' for the options\n", app.get_name().c_str(), e.what(),
                 failed == &app ? app.get_name().c_str() : (app.get_name() + " " + failed->get_name()).c_str());
    return 2;
  }
}

}  // namespace actiond::tools
