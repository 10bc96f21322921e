#include "actiond/app/model_locator.hpp"

#include <filesystem>
#include <system_error>

namespace actiond::app {

std::string locate_model(const std::string& configured, const std::string& argv0) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // A path, or a file in the working directory, is taken as it is; a bare name that is neither
  // names one of the shipped models (`model = "thesis6.model"` in config/thesis6.toml works
  // from any directory, and under systemd, whose working directory is /).
  if (!configured.empty() && (fs::path(configured).has_parent_path() || fs::exists(configured, ec))) return configured;
  const std::string name = configured.empty() ? "scenes-dmm.model" : configured;
  fs::path exe = fs::canonical("/proc/self/exe", ec);
  if (ec) exe = fs::absolute(argv0, ec);
  const fs::path dir = exe.parent_path();
  for (const fs::path& candidate : {dir / "models" / name, dir / ".." / "models" / name,
                                    dir / ".." / "share" / "actiond" / "models" / name,
                                    fs::path("/usr/share/actiond/models") / name}) {
    if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
  return configured;  // "" (no default model), or the name, whose loading then fails naming it
}

LocatedModel load_located_model(const std::string& configured, const recognition::RecognitionParams& params,
                                const std::string& argv0) {
  LocatedModel m{locate_model(configured, argv0), nullptr};
  if (m.path.empty()) return m;
  auto model = std::make_shared<recognition::ActionModel>(recognition::ActionModel::load(m.path));
  model->check_fits(params, m.path);  // a model that does not fit the config is refused
  m.model = std::move(model);
  return m;
}

}  // namespace actiond::app
