#pragma once
// A live synthetic scene as a FrameSource (for demos and soak tests), named by the URI
// `synth:people=3,seconds=60,seed=1` (the app maps the URI's options onto this constructor).
//   options: people (3), seconds (0 = endless), seed (1), size (640x480 | 320x240), fps (30),
//            actions (thesis6 | globalcues | ias15 | all | label,label,...)
// Paced at fps when SourceOptions::paced, else as fast as it renders. Timelines of an endless
// scene are planned ahead as it runs.
#include "actiond/io/frame_source.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/sim/scene_builder.hpp"
#include "actiond/sim/synthetic_camera.hpp"

#include <atomic>
#include <map>
#include <memory>
#include <string>

namespace actiond::sim {

class SynthSource : public io::FrameSource {
 public:
  // Throws InputError naming the option and what was expected.
  SynthSource(const std::map<std::string, std::string>& options, const io::SourceOptions& source = {});

  io::ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override { return intrinsics_; }
  double nominal_fps() const override { return fps_; }
  bool is_live() const override { return true; }
  std::string describe() const override;
  long frame_count() const override { return -1; }
  void interrupt() override { interrupted_ = true; }

 private:
  CameraIntrinsics intrinsics_;
  double fps_ = 30, seconds_ = 0;
  int people_ = 3;
  uint64_t seed_ = 1;
  std::string actions_ = "thesis6";
  bool paced_ = false;
  std::unique_ptr<ScenePlanner> planner_;
  std::unique_ptr<SyntheticCamera> camera_;
  int64_t start_ns_ = 0;
  std::atomic<bool> interrupted_{false};
};

}  // namespace actiond::sim
