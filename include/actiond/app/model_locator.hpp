#pragma once
#include <string>

namespace actiond::app {

// The action model to load: `configured` when set, else the default model shipped with actiond,
// looked up beside the executable (build tree and installed layouts) and in /usr/share/actiond.
// Returns "" when no default model can be found.
std::string locate_model(const std::string& configured, const std::string& argv0);

}  // namespace actiond::app
