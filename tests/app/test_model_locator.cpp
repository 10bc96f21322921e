#include "actiond/app/model_locator.hpp"

#include <doctest/doctest.h>

#include <filesystem>

using actiond::app::locate_model;

TEST_CASE("locate_model: a path is taken as it is, a bare name is looked up among the shipped models") {
  CHECK(locate_model("/nowhere/x.model", "t") == "/nowhere/x.model");
  CHECK(locate_model("models/x.model", "t") == "models/x.model");
  // Not a file anywhere: returned as it is, so that loading it fails naming it.
  CHECK(locate_model("no-such-model-7f3a.model", "t") == "no-such-model-7f3a.model");
  // Empty: the default model when one is found beside the test binary (the build tree sits in
  // the source tree in the README's builds), else "" (no model).
  const std::string def = locate_model("", "t");
  if (def.empty()) {
    MESSAGE("SKIP: no shipped model beside the test binary");
    return;
  }
  CHECK(std::filesystem::path(def).filename() == "scenes-dmm.model");
  CHECK(std::filesystem::path(def).is_absolute());
  CHECK(locate_model("scenes-dmm.model", "t") == def);
  CHECK(std::filesystem::path(locate_model("thesis6.model", "t")).is_absolute());  // config/thesis6.toml's
}
