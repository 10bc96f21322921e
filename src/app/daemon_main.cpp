#include "actiond/app/daemon_main.hpp"

#include "actiond/app/config.hpp"
#include "actiond/app/config_reference.hpp"
#include "actiond/app/daemon.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/core/log_format.hpp"
#include "actiond/version.hpp"

#include <cstdio>
#include <cstring>
#include <string>

namespace actiond::app {
namespace {

constexpr const char* kUsage = R"(usage: actiond [options]

Recognises what every person in front of an RGB-D camera is doing and publishes it.

options:
  --config FILE            configuration file (TOML; see config/actiond.toml)
  --set SECTION.KEY=VALUE  override one key of the file (repeatable; kept across SIGHUP reloads),
                           e.g. --set recognition.descriptor.facing=cloud
  --input URI              frame source (overrides `input`): openni://[SERIAL|Dummy], FILE.oni,
                           FILE.rgbd, FILE.pcd, DIR (of PCD files), tum:DIR, seq:DIR, synth:k=v,...
  --model FILE             action model (overrides `model`; default: the shipped scenes-dmm model;
                           `none`: no model, the global cues only)
  --headless               no sockets: JSON lines on stdout (events, and frames with --print frames);
                           ends at the end of a recording with a summary line
  --print frames           headless: also print one `frame` line per frame
  --fast                   do not pace a recording at its frame rate
  --exit-at-end            not headless: exit when a recording ends (default: keep serving)
  --masks                  take people from the recording's instance masks, not the detector
  --check-config FILE      run every check of a start on FILE (model, input URI, token file, listen
                           address, webhooks and their actions), without opening the camera; exit
                           0 when the daemon would start, 2 with each problem otherwise
  --print-default-config   print the default configuration file and exit
  --print-config-reference print the configuration reference (markdown, docs/configuration.md) and exit
  --log-level LEVEL        trace, debug, info, warn, error, off (overrides the config)
  --version                print the version and exit
  --help                   print this help and exit
)";

// An error line on stderr; under journald every line of it carries the priority (a config error
// lists its problems one a line), so `journalctl -p err` shows them all.
void print_error(spdlog::level::level_enum level, const std::string& text) {
  const std::string prefix = log::line_prefix(level);
  std::string out = prefix + "actiond: ";
  for (char c : text) {
    out += c;
    if (c == '\n') out += prefix;
  }
  out += '\n';
  std::fputs(out.c_str(), stderr);
}

}  // namespace

int daemon_main(int argc, char** argv) {
  RunOptions run;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) throw InputError(std::string(name) + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--help" || a == "-h") {
        std::fputs(kUsage, stdout);
        return 0;
      } else if (a == "--version") {
        std::printf("actiond %s\n", kVersion);
        return 0;
      } else if (a == "--print-default-config") {
        std::fputs(default_config_text().c_str(), stdout);
        return 0;
      } else if (a == "--print-config-reference") {
        Config defaults;
        std::fputs(config_reference_markdown(make_option_table(defaults)).c_str(), stdout);
        return 0;
      } else if (a == "--check-config") {
        // Everything the daemon checks at start (not only the syntax), without opening the camera.
        std::string path = value("--check-config");
        RunOptions check = run;
        check.config_path = path;
        Config config = effective_config(check);
        const auto problems = check_startup(config);
        for (const auto& p : problems) std::fprintf(stderr, "actiond: %s: %s\n", path.c_str(), p.c_str());
        if (!problems.empty()) return 2;
        std::printf("%s: valid\n", path.c_str());
        return 0;
      } else if (a == "--config") {
        run.config_path = value("--config");
      } else if (a == "--set") {
        run.overrides.push_back(value("--set"));
      } else if (a == "--log-level") {
        run.log_level = value("--log-level");
      } else if (a == "--input") {
        run.input = value("--input");
      } else if (a == "--model") {
        run.model = value("--model");
      } else if (a == "--headless") {
        run.headless = true;
      } else if (a == "--print") {
        std::string what = value("--print");
        if (what != "frames") throw InputError("--print takes 'frames', not '" + what + "'");
        run.print_frames = true;
      } else if (a == "--fast") {
        run.fast = true;
      } else if (a == "--exit-at-end") {
        run.exit_at_end = true;
      } else if (a == "--masks") {
        run.use_masks = true;
      } else {
        print_error(spdlog::level::err, "unknown option '" + a + "' (see --help)");
        return 2;
      }
    } catch (const InputError& e) {
      print_error(spdlog::level::err, e.what());
      return 2;
    }
  }
  try {
    Config config = effective_config(run);
    log::set_format(config.general.log_format);
    log::set_level(config.general.log_level);
    return run_daemon(std::move(config), run);
  } catch (const InputError& e) {
    print_error(spdlog::level::err, e.what());
    return 2;
  } catch (const std::exception& e) {
    print_error(spdlog::level::critical, std::string("fatal: ") + e.what());
    return 1;
  }
}

}  // namespace actiond::app
