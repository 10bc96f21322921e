#pragma once
#include <string>

namespace actiond::app {

// The action model to load. `configured` as it is when it is a path (has a directory part) or a
// file in the working directory; otherwise the shipped model of that name (empty: the default
// thesis6.model), looked up beside the executable (build tree and installed layouts) and in
// /usr/share/actiond/models. Returns `configured` when nothing is found ("" when it was empty:
// no model).
std::string locate_model(const std::string& configured, const std::string& argv0);

}  // namespace actiond::app
