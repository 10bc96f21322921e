#pragma once
// A virtual RGB-D camera looking at a Scene: renders frame after frame at the sensor's rate with
// timestamp jitter and dropped frames, applies the depth sensor model and fills the ground truth
// (people with labels and camera-frame joints, instance ids, scene flow).
// Every frame's randomness comes from mix_seed(seed, sensor frame number): the same seed gives the
// same bytes, whatever is read before.
#include "actiond/core/frame.hpp"
#include "actiond/sim/renderer.hpp"
#include "actiond/sim/scene.hpp"
#include "actiond/sim/sensor.hpp"

#include <functional>

namespace actiond::sim {

class SyntheticCamera {
 public:
  SyntheticCamera(Scene scene, const SensorParams& sensor, uint64_t seed, double fps = 30.0);

  // The next delivered frame; false once the scene's duration has passed (never for duration 0).
  bool next(Frame& out);
  // Called before each frame with its time (live scenes extend their timelines from here).
  void on_time(std::function<void(Scene&, double)> f) { on_time_ = std::move(f); }

  Scene& scene() { return scene_; }
  const Scene& scene() const { return scene_; }
  const DepthSensor& sensor() const { return sensor_; }
  double fps() const { return fps_; }
  uint64_t frames_delivered() const { return delivered_; }
  uint64_t frames_dropped() const { return dropped_; }
  // Frames the sensor will deliver at most (duration * fps), or -1 when endless.
  long frame_budget() const;

 private:
  Scene scene_;
  Renderer renderer_;
  DepthSensor sensor_;
  uint64_t seed_;
  double fps_;
  uint64_t sensor_frame_ = 0, delivered_ = 0, dropped_ = 0;
  std::function<void(Scene&, double)> on_time_;
  std::vector<uint32_t> visible_;
};

}  // namespace actiond::sim
