#include "actiond/sim/synth_source.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/sim/recording.hpp"

#include <chrono>
#include <cstdlib>
#include <thread>

namespace actiond::sim {

namespace {
double number(const std::map<std::string, std::string>& o, const std::string& key, double def, double lo, double hi) {
  auto it = o.find(key);
  if (it == o.end()) return def;
  char* end = nullptr;
  const double x = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end || x < lo || x > hi)
    throw InputError("synth source: " + key + "='" + it->second + "' is not a number in [" + std::to_string(lo) +
                     ", " + std::to_string(hi) + "]");
  return x;
}
}  // namespace

SynthSource::SynthSource(const std::map<std::string, std::string>& o, const io::SourceOptions& source) {
  for (const auto& [k, v] : o)
    if (k != "people" && k != "seconds" && k != "seed" && k != "size" && k != "fps" && k != "actions")
      throw InputError("synth source: unknown option '" + k + "' (known: people, seconds, seed, size, fps, actions)");
  people_ = int(number(o, "people", 3, 0, 64));
  seconds_ = number(o, "seconds", 0, 0, 1e7);
  seed_ = uint64_t(number(o, "seed", 1, 0, 9.0e15));
  fps_ = number(o, "fps", 30, 1, 120);
  intrinsics_ = intrinsics_for_size(o.count("size") ? o.at("size") : "640x480");
  if (o.count("actions")) actions_ = o.at("actions");
  paced_ = source.paced;
  planner_ = std::make_unique<ScenePlanner>(seed_, people_, action_set(actions_), intrinsics_);
  const double horizon = seconds_ > 0 ? seconds_ + 1.0 : 30.0;
  planner_->plan_until(horizon);
  Scene scene = planner_->scene();
  scene.duration = seconds_;
  camera_ = std::make_unique<SyntheticCamera>(std::move(scene), SensorParams{}, mix_seed(seed_, 0xF4A3E), fps_);
  if (seconds_ <= 0) {
    ScenePlanner* planner = planner_.get();
    camera_->on_time([planner](Scene& s, double t) {
      // Keep at least 20 s of planned future (the flow looks a little ahead too).
      if (!s.people.empty() && s.people.front().end() < t + 20) planner->extend(s, t + 40);
    });
  }
}

io::ReadStatus SynthSource::next(Frame& out) {
  if (interrupted_.exchange(false)) return io::ReadStatus::Timeout;
  if (!camera_->next(out)) return io::ReadStatus::End;
  if (paced_) {
    if (start_ns_ == 0) start_ns_ = monotonic_ns() - out.timestamp_ns;
    const int64_t due = start_ns_ + out.timestamp_ns;
    const int64_t wait = due - monotonic_ns();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(wait, 1'000'000'000)));
  }
  return io::ReadStatus::Frame;
}

std::string SynthSource::describe() const {
  return "synth:people=" + std::to_string(people_) + ",seconds=" + std::to_string(int(seconds_)) +
         ",seed=" + std::to_string(seed_) + " (" + std::to_string(intrinsics_.width) + "x" +
         std::to_string(intrinsics_.height) + " at " + std::to_string(int(fps_)) + " fps, actions " + actions_ + ")";
}

}  // namespace actiond::sim
