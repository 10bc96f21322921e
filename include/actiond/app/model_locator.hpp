#pragma once
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/params.hpp"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace actiond::app {

// `model = "none"`: run without an action model, the global cues alone label actions. Any other
// value, "" included, must give a model: a box never runs without recognition unnoticed.
inline constexpr const char* kNoModel = "none";
inline constexpr const char* kDefaultModelName = "scenes-dmm.model";

// Where the shipped models are, in order: beside the executable (the build tree, which copies
// models/ there at build time), ../share/actiond/models (an installed prefix), then
// /usr/share/actiond/models (the package).
std::vector<std::filesystem::path> shipped_model_dirs();

// The action model file to load. `configured` as it is when it is a path (has a directory part)
// or a file in the working directory; otherwise the shipped model of that name ("": the default
// scenes-dmm.model), the first found in `dirs`. Returns "" when a bare name is in none of them.
std::string locate_model(const std::string& configured, const std::vector<std::filesystem::path>& dirs);
inline std::string locate_model(const std::string& configured) {
  return locate_model(configured, shipped_model_dirs());
}

// The located model, loaded and refused unless it fits `params` (ActionModel::check_fits), as the
// daemon and the benches run it. `configured == "none"`: path "none" and no model. Throws
// InputError when no model is found (naming every place looked in), when it cannot be loaded
// (naming its path) or when it does not fit.
struct LocatedModel {
  std::string path;
  std::shared_ptr<const recognition::ActionModel> model;
};
LocatedModel load_located_model(const std::string& configured, const recognition::RecognitionParams& params,
                                const std::vector<std::filesystem::path>& dirs = shipped_model_dirs());

}  // namespace actiond::app
