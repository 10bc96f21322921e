#pragma once
// Runs the real pipeline (perception, tracking, flow) over one recorded clip, frame by frame, for
// the training and evaluation tools: they see each person's flow cloud as the daemon would.
#include "actiond/app/config.hpp"
#include "actiond/core/annotation.hpp"
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/recognition/training.hpp"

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
  // The truth person this frame: with masks the track itself; with the detector the instance id
  // that most of the detection's pixels carry (0 = none, or the clip has no instance ids).
  uint32_t truth = 0;
  float truth_share = 0;  // fraction of the detection's pixels that carry `truth`
};

struct ClipFrame {
  size_t index = 0;
  double t = 0;  // seconds since the clip's first frame
  std::vector<ClipPerson> people;
  const Annotation* truth = nullptr;  // the frame's ground truth (may be empty)
  const DepthImage* depth = nullptr;  // the frame's depth image (truth.instance's pixels, when both are full size)
};

struct ClipOptions {
  // Take people from the frame's instance ids (synthetic truth, MSR masks) instead of the
  // detector and tracker; where no ground plane is found, "up" is the camera's image up.
  bool use_masks = false;
};

// Calls on_frame for every frame of the clip at `uri`. Throws InputError on unreadable input.
void run_clip(const std::string& uri, const Config& config, const ClipOptions& options,
              const std::function<void(const ClipFrame&)>& on_frame);

// Runs a continuous scene and keeps every track's descriptors (one set per variant), each frame
// labelled with the class index in `classes` of the action its truth person (ClipPerson::truth)
// does then; -1 where that action is not a class, or where less than half of the detection lies
// on that person (two people merged, or mostly furniture).
recognition::ClipFeatureCollector collect_scene(const std::string& uri, const Config& config, const ClipOptions& options,
                                                const std::vector<std::string>& classes,
                                                const std::vector<recognition::DescriptorParams>& variants);
// The collected tracks as per-frame labelled clips (descriptor variant `variant`), leaving out
// tracks with fewer than `min_frames` descriptors; the actor is "scene".
std::vector<recognition::LabelledClip> scene_clips(const recognition::ClipFeatureCollector& c, size_t variant,
                                                   int min_frames);

}  // namespace actiond::app
