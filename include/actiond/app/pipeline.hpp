#pragma once
// The Pipeline wires the boxes of one frame's way (DESIGN.md): perception -> tracking -> flow ->
// recognition (classifier + global cues) -> events. It owns every box and their buffers, and only
// wires them; it runs on the pipeline thread and knows nothing of sockets.
#include "actiond/app/config.hpp"
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"
#include "actiond/service/event.hpp"

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace actiond::recognition {
class ActionModel;
}
namespace actiond::flow {
struct FlowCloud;
}
namespace actiond::perception {
class BackgroundModel;
}

namespace actiond::app {

// A confirmed person in this frame (the headless `frame` line, GET /tracks).
struct PersonReport {
  uint32_t track = 0;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // ground frame, metres
  Eigen::Vector3f velocity = Eigen::Vector3f::Zero();  // m/s
  Eigen::Vector3f box = Eigen::Vector3f::Zero();       // width, depth, height, metres
  Eigen::Vector3f box_min = Eigen::Vector3f::Zero(), box_max = Eigen::Vector3f::Zero();
  float height = 0;                                    // top of the head above the floor
  std::string action;                                  // "" = none yet
  float confidence = 0;
  double since = 0;       // Unix seconds: when the current action started
  double first_seen = 0;  // Unix seconds
};

// Seconds spent in each stage for the last frame.
struct StageTimes {
  double perception = 0, tracking = 0, flow = 0, recognition = 0, total = 0;
};

// What a counter (PipelineOptions::probe) advanced by in each stage of the last frame; `total`
// covers the whole of process(), so total minus the stages is the wiring between them.
struct StageCounts {
  long perception = 0, tracking = 0, flow = 0, recognition = 0, total = 0;
};

struct PipelineOptions {
  bool use_masks = false;  // people from the frame's instance ids instead of the detector
  // Read at the start and end of every stage (actiond-bench passes its allocation counter, so
  // that allocations are told per stage); empty: counts() stays zero.
  std::function<long()> probe;
};

class Pipeline {
 public:
  // `model` may be null: then only the global cues label actions. `time_base` is the Unix time
  // that stream time 0 maps to (event times are time_base + frame time since the first frame).
  Pipeline(const Config& config, const CameraIntrinsics& intrinsics,
           std::shared_ptr<const recognition::ActionModel> model, double time_base,
           PipelineOptions options = {});
  ~Pipeline();

  void process(const Frame& frame);

  const std::vector<PersonReport>& people() const;      // confirmed tracks now
  const std::vector<service::Event>& events() const;    // what this frame started or ended
  const StageTimes& times() const;
  const StageCounts& counts() const;                    // zero without options.probe
  double stream_time() const;                           // seconds since the first frame
  uint64_t people_seen() const;                         // distinct confirmed tracks so far
  bool ground_found() const;
  // The floor the detector saw this frame (not only the configured mounting): the camera's height
  // above it (metres) and how far it is pitched down (degrees); false when it saw none.
  bool floor_seen(double& camera_height_m, double& tilt_deg) const;
  // This frame's flow of a track (null when it has none), for the training and view tools.
  const flow::FlowCloud* flow_of(uint32_t track) const;
  // The depth-image pixels (row * width + col) of a track's detection in this frame, appended
  // to `out` (nothing when it was missed, and with masks), so that the evaluation tools can
  // match tracks to the truth instance ids.
  void detection_pixels(uint32_t track, std::vector<uint32_t>& out) const;
  // The learned empty room of the perception stage (saved and restored by the daemon).
  perception::BackgroundModel& background();
  // Ends every open action and track (end of input): their events land in events().
  void finish();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace actiond::app
