#include "actiond/sim/synth_source.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/sim/recording.hpp"

#include <algorithm>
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
const char* const kKnown[] = {"people", "seconds", "seed", "size", "fps", "actions", "stall_after", "stall_for",
                              "stall_every", "unplug_after", "unplug_for", "unplug_every"};

SynthSource::Fault fault(const std::map<std::string, std::string>& o, const std::string& name) {
  SynthSource::Fault f;
  f.after = number(o, name + "_after", -1, 0, 1e7);
  f.length = number(o, name + "_for", 0, 0, 3600);
  f.every = number(o, name + "_every", 0, 0, 1e7);
  const bool any = o.count(name + "_after") || o.count(name + "_for") || o.count(name + "_every");
  if (any && (f.after < 0 || f.length <= 0))
    throw InputError("synth source: " + name + "_after=S and " + name + "_for=T (T > 0) go together");
  if (f.every > 0 && f.every <= f.length)
    throw InputError("synth source: " + name + "_every must be longer than " + name + "_for");
  if (!any) f.after = -1;
  return f;
}

}  // namespace

void SynthSource::check_options(const std::map<std::string, std::string>& o) {
  for (const auto& [k, v] : o)
    if (std::find(std::begin(kKnown), std::end(kKnown), k) == std::end(kKnown))
      throw InputError("synth source: unknown option '" + k +
                       "' (known: people, seconds, seed, size, fps, actions, stall_after, stall_for, stall_every, "
                       "unplug_after, unplug_for, unplug_every)");
  number(o, "people", 3, 0, 64);
  number(o, "seconds", 0, 0, 1e7);
  number(o, "seed", 1, 0, 9.0e15);
  number(o, "fps", 30, 1, 120);
  intrinsics_for_size(o.count("size") ? o.at("size") : "640x480");
  if (o.count("actions")) action_set(o.at("actions"));
  fault(o, "stall");
  fault(o, "unplug");
}

SynthSource::SynthSource(const std::map<std::string, std::string>& o, const io::SourceOptions& source) {
  check_options(o);
  stall_ = fault(o, "stall");
  unplug_ = fault(o, "unplug");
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

// A fault window due at stream time `t`: waits (at most 100 ms a call) until it is over; true while
// it lasts. The stream time stands still meanwhile, and pacing resumes where it stopped.
bool SynthSource::in_fault(Fault& f, double t) {
  if (f.after < 0) return false;
  const int64_t now = monotonic_ns();
  if (f.until_ns == 0) {
    if (t < f.after) return false;
    f.until_ns = now + int64_t(f.length * 1e9);
  }
  if (now >= f.until_ns) {
    if (start_ns_) start_ns_ += int64_t(f.length * 1e9);
    f.until_ns = 0;
    f.after = f.every > 0 ? f.after + f.every : -1;
    return false;
  }
  std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(f.until_ns - now, 100'000'000)));
  return true;
}

io::ReadStatus SynthSource::next(Frame& out) {
  if (interrupted_.exchange(false)) return io::ReadStatus::Timeout;
  const double t = double(delivered_) / fps_;
  if (in_fault(unplug_, t)) {
    std::lock_guard lock(error_mutex_);
    fault_error_ = "synthetic camera unplugged";
    return io::ReadStatus::Error;
  }
  if (in_fault(stall_, t)) return io::ReadStatus::Timeout;
  if (!camera_->next(out)) return io::ReadStatus::End;
  if (paced_) {
    if (start_ns_ == 0) start_ns_ = monotonic_ns() - out.timestamp_ns;
    const int64_t due = start_ns_ + out.timestamp_ns;
    const int64_t wait = due - monotonic_ns();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(wait, 1'000'000'000)));
  }
  ++delivered_;
  return io::ReadStatus::Frame;
}

std::string SynthSource::error() const {
  std::lock_guard lock(error_mutex_);
  return fault_error_;
}

std::string SynthSource::describe() const {
  return "synth:people=" + std::to_string(people_) + ",seconds=" + std::to_string(int(seconds_)) +
         ",seed=" + std::to_string(seed_) + " (" + std::to_string(intrinsics_.width) + "x" +
         std::to_string(intrinsics_.height) + " at " + std::to_string(int(fps_)) + " fps, actions " + actions_ + ")";
}

}  // namespace actiond::sim
