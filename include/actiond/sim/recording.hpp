#pragma once
// Writing synthetic recordings to disk: .rgbd files with ground truth, a manifest.json, and
// optional contact-sheet previews. Used by `actiond-synth dataset` and `actiond-synth scene`.
//   manifest: {"clips": [{"path", "action", "actor", "rep", "frames"}]}, paths relative to it;
//   scene entries also carry "people": {"1": [{"action", "start_frame", "end_frame"}, ...]}
//   (end_frame exclusive, in delivered-frame indices).
// Each .rgbd header's metadata_json records the generator, options, seed, camera pose (height,
// tilt, roll, yaw, ground plane in camera coordinates), the sensor model and the joint names.
#include "actiond/sim/sensor.hpp"

#include <cstdint>
#include <string>

namespace actiond::sim {

struct DatasetOptions {
  std::string actions = "thesis6";
  int actors = 6;
  int reps = 1;
  uint64_t seed = 1;
  std::string out;  // directory
  int width = 640, height = 480;
  bool preview = false;
  double fps = 30.0;
  SensorParams sensor;
};

struct SceneOptions {
  int people = 3;
  double seconds = 20;
  uint64_t seed = 1;
  std::string out;  // FILE.rgbd
  std::string actions = "thesis6";
  int width = 640, height = 480;
  bool preview = false;
  double fps = 30.0;
  SensorParams sensor;
  // Per-pixel scene-flow truth (12 bytes a pixel, most of the file); off for demo recordings.
  bool flow_truth = true;
  // Keep every person wholly in the image (ScenePlanner in_view): benchmarks with K people in view.
  bool in_view = false;
  // Falls per person and minute (ScenePlanner): 0 = none.
  double falls_per_min = 0;
};

struct WriteSummary {
  size_t clips = 0;
  size_t frames = 0;
  size_t dropped = 0;
};

// Throws InputError on bad options or when files cannot be written.
WriteSummary write_dataset(const DatasetOptions& options);
WriteSummary write_scene(const SceneOptions& options);

// "640x480" or "320x240" -> intrinsics (default Kinect: fx = fy = 525 at VGA, scaled).
CameraIntrinsics intrinsics_for_size(const std::string& size);

}  // namespace actiond::sim
