#pragma once
// Per stage latency histograms of the pipeline (Prometheus buckets, seconds), for /metrics.
#include "actiond/app/pipeline.hpp"
#include "actiond/service/event.hpp"

#include <algorithm>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

namespace actiond::app {

struct StageHistograms {
  static constexpr double bounds[] = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5};
  std::vector<std::pair<std::string, service::StatusSnapshot::Histogram>> h;
  StageHistograms() {
    for (const char* name : {"perception", "tracking", "flow", "recognition", "total"}) {
      service::StatusSnapshot::Histogram x;
      x.bounds.assign(std::begin(bounds), std::end(bounds));
      x.counts.assign(x.bounds.size() + 1, 0);
      h.emplace_back(name, std::move(x));
    }
  }
  void add(const StageTimes& t) {
    const double v[] = {t.perception, t.tracking, t.flow, t.recognition, t.total};
    for (size_t i = 0; i < h.size(); ++i) {
      auto& x = h[i].second;
      const size_t b = size_t(std::lower_bound(x.bounds.begin(), x.bounds.end(), v[i]) - x.bounds.begin());
      ++x.counts[b];
      x.sum += v[i];
      ++x.count;
    }
  }
};

}  // namespace actiond::app
