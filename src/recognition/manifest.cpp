#include "actiond/recognition/manifest.hpp"

#include "actiond/core/error.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace actiond::recognition {

std::vector<ManifestClip> read_manifest(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot open the manifest");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("clips") || !j["clips"].is_array())
    throw InputError(path + ": expected {\"clips\": [...]}");
  const auto dir = std::filesystem::path(path).parent_path();
  std::vector<ManifestClip> out;
  for (size_t i = 0; i < j["clips"].size(); ++i) {
    const auto& c = j["clips"][i];
    const std::string where = path + ": clips[" + std::to_string(i) + "]";
    if (!c.is_object()) throw InputError(where + ": expected an object");
    ManifestClip m;
    if (!c.contains("path") || !c["path"].is_string()) throw InputError(where + ".path: expected a string");
    if (!c.contains("action") || !c["action"].is_string()) throw InputError(where + ".action: expected a string");
    m.path = (dir / c["path"].get<std::string>()).string();
    m.action = c["action"];
    if (c.contains("actor")) {
      if (c["actor"].is_string())
        m.actor = c["actor"];
      else if (c["actor"].is_number())
        m.actor = std::to_string(c["actor"].get<long>());
      else
        throw InputError(where + ".actor: expected a string or a number");
    }
    if (c.contains("rep") && c["rep"].is_number()) m.rep = c["rep"].get<int>();
    if (c.contains("frames") && c["frames"].is_number()) m.frames = c["frames"].get<int>();
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace actiond::recognition
