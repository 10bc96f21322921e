#pragma once
// Runs the real pipeline (perception, tracking, flow) over one recorded clip, frame by frame, for
// the training and evaluation tools: they see each person's flow cloud as the daemon would.
#include "actiond/app/config.hpp"
#include "actiond/core/annotation.hpp"
#include "actiond/flow/flow_cloud.hpp"

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace actiond::app {

struct ClipPerson {
  uint32_t track = 0;           // track id (with masks: the instance id)
  Eigen::Vector3f centroid;     // ground frame (z up), metres
  Eigen::Vector3f box;          // width, depth, height, metres
  const flow::FlowCloud* flow;  // this frame's flow cloud (empty on a track's first frame)
};

struct ClipFrame {
  size_t index = 0;
  double t = 0;  // seconds since the clip's first frame
  std::vector<ClipPerson> people;
  const Annotation* truth = nullptr;  // the frame's ground truth (may be empty)
};

struct ClipOptions {
  // Take people from the frame's instance ids (synthetic truth, MSR masks) instead of the
  // detector and tracker; where no ground plane is found, "up" is the camera's image up.
  bool use_masks = false;
};

// Calls on_frame for every frame of the clip at `uri`. Throws InputError on unreadable input.
void run_clip(const std::string& uri, const Config& config, const ClipOptions& options,
              const std::function<void(const ClipFrame&)>& on_frame);

}  // namespace actiond::app
