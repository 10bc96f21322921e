#pragma once
// Frames per second over the last `window_s` of wall time (0 when none came in it), for the
// status's fps.
#include <algorithm>
#include <cstdint>
#include <deque>

namespace actiond::app {

class RateMeter {
 public:
  explicit RateMeter(double window_s) : window_ns_(int64_t(window_s * 1e9)) {}
  void add(int64_t now_ns) {
    if (first_ns_ == 0) first_ns_ = now_ns;
    times_.push_back(now_ns);
    trim(now_ns);
  }
  double rate(int64_t now_ns) {
    trim(now_ns);
    if (times_.empty()) return 0.0;
    // Over the window, or over the time since the first frame while the run is younger.
    const double span = double(std::min(window_ns_, now_ns - first_ns_)) * 1e-9;
    return span > 0.05 ? double(times_.size()) / span : 0.0;
  }

 private:
  void trim(int64_t now_ns) {
    while (!times_.empty() && times_.front() <= now_ns - window_ns_) times_.pop_front();
  }
  int64_t window_ns_;
  int64_t first_ns_ = 0;
  std::deque<int64_t> times_;
};

}  // namespace actiond::app
