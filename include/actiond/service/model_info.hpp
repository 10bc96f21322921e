#pragma once
// What GET /api/v1/model shows: the action model the daemon runs (set by the app at start).
#include <string>
#include <vector>

namespace actiond::service {

struct ModelInfo {
  std::string path = "none";  // the model file, or "none" (the global cues only)
  std::vector<std::string> classes;
};

}  // namespace actiond::service
