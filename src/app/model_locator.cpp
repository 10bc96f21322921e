#include "actiond/app/model_locator.hpp"

#include <filesystem>
#include <system_error>

namespace actiond::app {

std::string locate_model(const std::string& configured, const std::string& argv0) {
  if (!configured.empty()) return configured;
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path exe = fs::canonical("/proc/self/exe", ec);
  if (ec) exe = fs::absolute(argv0, ec);
  const fs::path dir = exe.parent_path();
  const char* kName = "thesis6.model";
  for (const fs::path& candidate : {dir / "models" / kName, dir / ".." / "models" / kName,
                                    dir / ".." / "share" / "actiond" / "models" / kName,
                                    fs::path("/usr/share/actiond/models") / kName}) {
    if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
  return "";
}

}  // namespace actiond::app
