#pragma once
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/params.hpp"

#include <memory>
#include <string>

namespace actiond::app {

// The action model to load. `configured` as it is when it is a path (has a directory part) or a
// file in the working directory; otherwise the shipped model of that name (empty: the default
// thesis6.model), looked up beside the executable (build tree and installed layouts) and in
// /usr/share/actiond/models. Returns `configured` when nothing is found ("" when it was empty:
// no model).
std::string locate_model(const std::string& configured, const std::string& argv0);

// The located model (locate_model), loaded and refused unless it fits `params`
// (ActionModel::check_fits), as the daemon and the benches run it. path "" and no model: none
// configured and none shipped. Throws InputError when it cannot be loaded or does not fit.
struct LocatedModel {
  std::string path;
  std::shared_ptr<const recognition::ActionModel> model;
};
LocatedModel load_located_model(const std::string& configured, const recognition::RecognitionParams& params,
                                const std::string& argv0);

}  // namespace actiond::app
