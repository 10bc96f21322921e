#include "actiond/app/daemon_main.hpp"

#include "actiond/app/config.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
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
  --check-config FILE      validate FILE and exit (0 = valid)
  --print-default-config   print the default configuration file and exit
  --log-level LEVEL        trace, debug, info, warn, error, off (overrides the config)
  --version                print the version and exit
  --help                   print this help and exit
)";

}  // namespace

int daemon_main(int argc, char** argv) {
  std::string config_path, log_level;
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
      } else if (a == "--check-config") {
        std::string path = value("--check-config");
        load_config(path);
        std::printf("%s: valid\n", path.c_str());
        return 0;
      } else if (a == "--config") {
        config_path = value("--config");
      } else if (a == "--log-level") {
        log_level = value("--log-level");
      } else {
        std::fprintf(stderr, "actiond: unknown option '%s' (see --help)\n", a.c_str());
        return 2;
      }
    } catch (const InputError& e) {
      std::fprintf(stderr, "actiond: %s\n", e.what());
      return 2;
    }
  }
  try {
    Config config = config_path.empty() ? Config{} : load_config(config_path);
    log::set_level(log_level.empty() ? config.general.log_level : log_level);
    log::get("app")->error("the pipeline is not built yet: only --check-config, --print-default-config and --version work");
    return 1;
  } catch (const InputError& e) {
    std::fprintf(stderr, "actiond: %s\n", e.what());
    return 2;
  }
}

}  // namespace actiond::app
