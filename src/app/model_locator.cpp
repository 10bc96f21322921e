#include "actiond/app/model_locator.hpp"

#include "actiond/core/error.hpp"

#include <system_error>

namespace actiond::app {
namespace fs = std::filesystem;

std::vector<fs::path> shipped_model_dirs() {
  std::error_code ec;
  const fs::path dir = fs::canonical("/proc/self/exe", ec).parent_path();
  std::vector<fs::path> dirs;
  if (!ec) dirs = {dir / "models", (dir / ".." / "share" / "actiond" / "models").lexically_normal()};
  dirs.emplace_back("/usr/share/actiond/models");
  return dirs;
}

std::string locate_model(const std::string& configured, const std::vector<fs::path>& dirs) {
  std::error_code ec;
  // A path, or a file in the working directory, is taken as it is; a bare name that is neither
  // names one of the shipped models (`model = "thesis6.model"` in config/thesis6.toml works
  // from any directory, and under systemd, whose working directory is /).
  if (!configured.empty() && (fs::path(configured).has_parent_path() || fs::exists(configured, ec))) return configured;
  const std::string name = configured.empty() ? kDefaultModelName : configured;
  for (const fs::path& dir : dirs) {
    const fs::path candidate = dir / name;
    if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
  return "";
}

LocatedModel load_located_model(const std::string& configured, const recognition::RecognitionParams& params,
                                const std::vector<fs::path>& dirs) {
  if (configured == kNoModel) return {kNoModel, nullptr};
  LocatedModel m{locate_model(configured, dirs), nullptr};
  if (m.path.empty()) {
    const std::string name = configured.empty() ? kDefaultModelName : configured;
    std::string looked;
    for (const fs::path& dir : dirs) looked += (looked.empty() ? "" : ", ") + (dir / name).string();
    throw InputError("no action model '" + name + "' found (looked in " + looked +
                     "); set `model` to a model file, or `model = \"none\"` to run with the global cues only");
  }
  std::error_code ec;
  if (!fs::is_regular_file(m.path, ec)) throw InputError("action model '" + m.path + "' does not exist");
  auto model = std::make_shared<recognition::ActionModel>(recognition::ActionModel::load(m.path));
  model->check_fits(params, m.path);  // a model that does not fit the config is refused
  m.model = std::move(model);
  return m;
}

}  // namespace actiond::app
