#pragma once
// How every tool reads its command line (issue #23): one CLI11 table per tool (Debian's
// libcli11-dev), so that `--flag value` and `--flag=value`, `--help` on every tool and subcommand,
// and strict numbers (an error naming the flag, never atof's silent 0) come from one place and
// no tool hand-writes an argument loop. CLI11 rather than a table of our own: it already does
// subcommands, help text, ranges and sets of allowed values, and it is a Debian package.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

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

// An option of integers >= `min` joined by 'x' (a grid "4x4x2", a HOG layout "6x8"), one per
// pointer in `dims`, set only when the whole text is such a list.
inline CLI::Option* add_dims_option(CLI::App& app, const std::string& name, std::vector<int*> dims,
                                    const std::string& help, int min = 1) {
  std::string form;
  for (size_t i = 0; i < dims.size(); ++i) form += std::string(i ? "x" : "") + char('A' + i);
  const auto split = [n = dims.size(), min](const std::string& text, std::vector<int>& v) {
    v.clear();
    for (size_t at = 0;;) {
      const size_t x = text.find('x', at);
      int d = 0;
      if (!CLI::detail::lexical_cast(text.substr(at, x - at), d) || d < min) return false;
      v.push_back(d);
      if (x == std::string::npos) return v.size() == n;
      at = x + 1;
    }
  };
  const std::string expected = "expected " + form + " (integers >= " + std::to_string(min) + "), got '";
  return app
      .add_option_function<std::string>(
          name,
          [dims, split](const std::string& text) {
            std::vector<int> v;
            split(text, v);
            for (size_t i = 0; i < dims.size(); ++i) *dims[i] = v[i];
          },
          help)
      ->check(CLI::Validator(
          [split, expected](std::string& text) {
            std::vector<int> v;
            return split(text, v) ? std::string() : expected + text + "'";
          },
          form));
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

// A one-command tool's parse: `add` declares the options into `args`, then argv is parsed as
// parse_args does (its exit code when the tool should stop now).
template <class Args>
std::optional<int> parse_into(const std::string& tool, const std::string& about,
                              void (*add)(CLI::App&, Args&), Args& args, int argc, char** argv) {
  CLI::App app{about, tool};
  add(app, args);
  return parse_args(app, argc, argv);
}

}  // namespace actiond::tools
