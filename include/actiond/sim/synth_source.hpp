#pragma once
// A live synthetic scene as a FrameSource (for demos and soak tests), named by the URI
// `synth:people=3,seconds=60,seed=1` (the app maps the URI's options onto this constructor).
//   options: people (3), seconds (0 = endless), seed (1), size (640x480 | 320x240), fps (30),
//            actions (thesis6 | globalcues | ias15 | all | label,label,...)
//   faults (for tests and the soak bench; S, T, P in seconds of stream time / wall time):
//            stall_after=S,stall_for=T[,stall_every=P]   no frame for T wall seconds (next() times
//                                                        out) when the stream reaches S (S+P, ...)
//            unplug_after=S,unplug_for=T[,unplug_every=P] next() fails (Error, "unplugged") meanwhile
// Paced at fps when SourceOptions::paced, else as fast as it renders. Timelines of an endless
// scene are planned ahead as it runs.
#include "actiond/io/frame_source.hpp"
#include "actiond/io/source_uri.hpp"
#include "actiond/sim/scene_builder.hpp"
#include "actiond/sim/synthetic_camera.hpp"

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace actiond::sim {

class SynthSource : public io::FrameSource {
 public:
  // Throws InputError naming the option and what was expected.
  SynthSource(const std::map<std::string, std::string>& options, const io::SourceOptions& source = {});

  // The checks of the constructor without building the scene (for --check-config).
  static void check_options(const std::map<std::string, std::string>& options);

  io::ReadStatus next(Frame& out) override;
  std::string error() const override;
  CameraIntrinsics intrinsics() const override { return intrinsics_; }
  double nominal_fps() const override { return fps_; }
  bool is_live() const override { return true; }
  std::string describe() const override;
  long frame_count() const override { return -1; }
  void interrupt() override { interrupted_ = true; }

  struct Fault {
    double after = -1;   // stream seconds of the next window (-1 = none)
    double length = 0;   // wall seconds it lasts
    double every = 0;    // period (0 = once)
    int64_t until_ns = 0;  // monotonic end of the window in progress (0 = none)
  };

 private:
  bool in_fault(Fault& f, double t);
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
  uint64_t delivered_ = 0;
  Fault stall_, unplug_;
  mutable std::mutex error_mutex_;
  std::string fault_error_;
};

}  // namespace actiond::sim
