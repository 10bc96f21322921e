// The whole pipeline in steady state (issue #9): once its first frames have run, a synthetic
// 3-person scene (detector, tracker, flow, recogniser with the shipped model) allocates nothing
// per frame. The per-person pools are warm from construction (core/headroom.hpp), so people who
// come closer, tracks that split and merge, and new track ids cost no allocation either.
// actiond-bench pipeline measures the same on VGA scenes, counting malloc as well.
#include "actiond/app/config.hpp"
#include "actiond/app/pipeline.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/sim/synth_source.hpp"

#include "alloc_count.hpp"  // this binary's counting operator new

#include <doctest/doctest.h>

#include <filesystem>
#include <memory>

using namespace actiond;

TEST_CASE("Pipeline: no allocation per frame after warm-up on a 3-person scene") {
  // The default config and the default model (depth motion maps, DMM-HOG, kernel ridge).
  const std::string model_path = std::string(ACTIOND_SOURCE_DIR) + "/models/scenes-dmm.model";
  REQUIRE(std::filesystem::exists(model_path));
  auto model = std::make_shared<const recognition::ActionModel>(recognition::ActionModel::load(model_path));
  // (Options parsed from a URI: a std::map built here would inline this file's operator new.)
  sim::SynthSource source(io::parse_source_uri("synth:people=3,seconds=6,seed=5,size=320x240").options);
  app::Config config;
  model->check_fits(config.recognition, model_path);
  app::Pipeline pipeline(config, source.intrinsics(), model, 0.0);
  Frame f;
  int frames = 0, counted = 0, with_people = 0;
  long allocations = 0;
  while (source.next(f) == io::ReadStatus::Frame) {  // rendering is not counted
    const bool steady = frames >= 60;                // 2 s of warm-up
    g_allocations = 0;
    g_counting = steady;
    pipeline.process(f);
    g_counting = false;
    // Events (a track born or lost, an action started) are copied out and may allocate; the
    // frames without one must not.
    if (steady && pipeline.events().empty()) {
      allocations += g_allocations, ++counted;
      with_people += !pipeline.people().empty();
    }
    ++frames;
  }
  CHECK(frames > 170);
  CHECK(counted > 80);
  CHECK(with_people > 60);  // people were there to track, flow and recognise
  CHECK(allocations == 0);
}
