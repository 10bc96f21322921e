#pragma once
// One spdlog logger per module ("io", "flow", ...), all sharing one sink on stderr, so the level
// set from config or --log-level applies everywhere.
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace actiond::log {

std::shared_ptr<spdlog::logger> get(const std::string& module);
// "trace", "debug", "info", "warn", "error", "off"; throws InputError on an unknown name.
void set_level(const std::string& level);

}  // namespace actiond::log
