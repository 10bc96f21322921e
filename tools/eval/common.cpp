#include "eval/common.hpp"

#include "actiond/core/error.hpp"

#include <fstream>
#include <sstream>

namespace actiond::tools::eval {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, sep);)
    if (!x.empty()) out.push_back(x);
  return out;
}

void write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream f(path);
  f << j.dump(2) << '\n';
  if (!f) throw InputError(path + ": cannot write");
}

void add_config_options(CLI::App& app, std::string& config_path, std::vector<std::string>& sets) {
  app.add_option("--config", config_path, "config file (default: the built-in defaults)");
  app.add_option("--set", sets, "KEY=VALUE: override one config key (repeatable)");
}

app::Config configure(const std::string& config_path, const std::vector<std::string>& sets) {
  app::Config config = config_path.empty() ? app::Config{} : app::load_config(config_path);
  app::OptionTable table = app::make_option_table(config);
  for (const auto& s : sets) table.load_override(s);
  return config;
}

}  // namespace actiond::tools::eval
