#pragma once
// Frame latency (capture to processed) as a fixed histogram: 1 ms buckets up to 2 s, the rest in
// the last one. Fixed memory however long the daemon runs; quantiles to the millisecond.
#include <array>
#include <cstddef>
#include <cstdint>

namespace actiond::app {

class LatencyHistogram {
 public:
  static constexpr size_t buckets = 2000;  // bucket i: [i, i + 1) ms

  void add(double seconds) {
    const double ms = seconds * 1e3;
    const size_t i = ms <= 0 ? 0 : ms >= double(buckets - 1) ? buckets - 1 : size_t(ms);
    ++counts_[i];
    ++total_;
  }
  uint64_t count() const { return total_; }
  // The upper edge of the bucket holding quantile q (0..1), seconds; 0 when empty.
  double quantile(double q) const {
    if (total_ == 0) return 0;
    const uint64_t rank = uint64_t(q * double(total_ - 1)) + 1;
    uint64_t seen = 0;
    for (size_t i = 0; i < buckets; ++i)
      if ((seen += counts_[i]) >= rank) return double(i + 1) * 1e-3;
    return double(buckets) * 1e-3;
  }

 private:
  std::array<uint64_t, buckets> counts_{};
  uint64_t total_ = 0;
};

}  // namespace actiond::app
