#include "actiond/sim/synthetic_camera.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::sim {

SyntheticCamera::SyntheticCamera(Scene scene, const SensorParams& sensor, uint64_t seed, double fps)
    : scene_(std::move(scene)),
      renderer_(scene_.camera.intrinsics),
      sensor_(scene_.camera.intrinsics, sensor),
      seed_(seed),
      fps_(fps) {
  renderer_.prepare_static(scene_);
}

long SyntheticCamera::frame_budget() const {
  return scene_.duration > 0 ? long(std::ceil(scene_.duration * fps_ - 1e-9)) : -1;
}

bool SyntheticCamera::next(Frame& out) {
  const SensorParams& sp = sensor_.params();
  for (;;) {
    const uint64_t k = sensor_frame_;
    const double nominal = double(k) / fps_;
    if (scene_.duration > 0 && nominal >= scene_.duration - 1e-9) return false;
    ++sensor_frame_;
    Rng rng(mix_seed(seed_, 0x5E5503ull, k));
    const double jitter = std::clamp(double(rng.normal()) * sp.timestamp_jitter_s, -0.4 / fps_, 0.4 / fps_);
    if (sp.drop_probability > 0 && rng.uniform() < sp.drop_probability) {
      ++dropped_;
      continue;
    }
    const double t = nominal + jitter;
    if (on_time_) on_time_(scene_, t);
    renderer_.render(scene_, t);
    sensor_.capture(renderer_.buffers(), rng, out);
    out.timestamp_ns = int64_t(std::llround(t * 1e9));
    out.index = delivered_++;
    // People in view (at least one pixel), with their label and camera-frame joints.
    const auto& inst = out.truth.instance;
    visible_.assign(65536, 0);
    for (uint16_t id : inst) ++visible_[id];
    out.truth.people.clear();
    for (const PersonSnapshot& p : renderer_.people()) {
      if (visible_[p.id] == 0 || p.action[0] == '\0') continue;
      PersonTruth pt;
      pt.id = p.id;
      pt.action = p.action;
      pt.joints.assign(p.joints.begin(), p.joints.end());
      out.truth.people.push_back(std::move(pt));
    }
    return true;
  }
}

}  // namespace actiond::sim
