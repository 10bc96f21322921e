#pragma once
// Scoring detections against the synthetic world's truth (actiond-eval track, actiond-bench
// detect-rooms).
#include "actiond/core/frame.hpp"
#include "actiond/perception/detection.hpp"

#include <cstdint>
#include <map>

namespace actiond::tools {

// The truth instance that owns at least half of a detection's pixels, 0 for none (a false
// person, or one merged from several).
inline uint16_t truth_owner(const perception::Detection& d, const Frame& f) {
  std::map<uint16_t, int> votes;
  for (uint32_t px : d.pixels)
    if (px < f.truth.instance.size()) ++votes[f.truth.instance[px]];
  for (auto [id, n] : votes)
    if (id != 0 && 2 * n >= int(d.pixels.size())) return id;
  return 0;
}

}  // namespace actiond::tools
