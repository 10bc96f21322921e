#include "actiond/app/model_locator.hpp"
#include "actiond/core/error.hpp"
#include "actiond/recognition/params.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <filesystem>

using namespace actiond;
using actiond::app::locate_model;
namespace fs = std::filesystem;

TEST_CASE("locate_model: a path is taken as it is, a bare name is looked up among the shipped models") {
  CHECK(locate_model("/nowhere/x.model") == "/nowhere/x.model");
  CHECK(locate_model("models/x.model") == "models/x.model");
  // A bare name found nowhere: "" (load_located_model then names every place it looked in).
  CHECK(locate_model("no-such-model-7f3a.model").empty());
  // The build copies models/ beside its binaries: the default is found there, in the build folder
  // itself, wherever that folder is (an out-of-tree build too), not in the source tree.
  const std::string def = locate_model("");
  REQUIRE_FALSE(def.empty());
  CHECK(def == fs::weakly_canonical(test::binary_dir() / "models" / "scenes-dmm.model").string());
  CHECK(locate_model("scenes-dmm.model") == def);
  CHECK(fs::path(locate_model("thesis6.model")).is_absolute());  // config/thesis6.toml's
}

TEST_CASE("load_located_model: a missing model is an error naming where it looked; \"none\" runs without one") {
  const auto dir = test::scratch_dir("model-locator-empty");
  recognition::RecognitionParams params;
  const std::string where = (dir / "scenes-dmm.model").string();
  CHECK_THROWS_WITH_AS(app::load_located_model("", params, {dir}), doctest::Contains(where.c_str()), InputError);
  CHECK_THROWS_WITH_AS(app::load_located_model("", params, {dir}), doctest::Contains("model = \"none\""), InputError);
  CHECK_THROWS_WITH_AS(app::load_located_model("/nowhere/x.model", params, {dir}),
                       doctest::Contains("'/nowhere/x.model' does not exist"), InputError);
  const app::LocatedModel none = app::load_located_model("none", params, {dir});
  CHECK(none.path == "none");
  CHECK(none.model == nullptr);
  // The shipped default, from the build folder's copy, loads and fits the default config.
  const app::LocatedModel shipped = app::load_located_model("", params);
  REQUIRE(shipped.model != nullptr);
  CHECK(fs::path(shipped.path).parent_path() == fs::weakly_canonical(test::binary_dir() / "models"));
}
