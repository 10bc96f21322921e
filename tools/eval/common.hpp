#pragma once
// What the actiond-eval subcommands (tools/eval/*.cpp) share.
#include "actiond/app/config.hpp"
#include "common/cli.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace actiond::tools::eval {

// The non-empty pieces of `s` between the separators.
std::vector<std::string> split(const std::string& s, char sep = ',');

// Writes `j` indented by two, and a newline, to `path`; throws InputError when it cannot.
void write_json(const std::string& path, const nlohmann::json& j);

// --config FILE and --set KEY=VALUE (repeatable): the pipeline configured as the daemon's is.
void add_config_options(CLI::App& app, std::string& config_path, std::vector<std::string>& sets);

// The config those two options give: the file's (or the defaults), then each KEY=VALUE on top.
app::Config configure(const std::string& config_path, const std::vector<std::string>& sets);

}  // namespace actiond::tools::eval
