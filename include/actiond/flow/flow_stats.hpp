#pragma once
// What happened to one person's flow in one frame: counts per stage, so that the rejection can be
// judged (thesis 5.3.2: "a substantial trade-off between the noise removal and the rejection").
#include <cstddef>

namespace actiond::flow {

struct FlowStats {
  bool has_previous = false;  // false: first frame of the track, or dt out of range: no flow
  double dt = 0;              // seconds
  size_t points = 0;          // current cloud
  size_t queried = 0;         // after change detection (= points when it is off)
  size_t matched = 0;         // correspondences from the matcher
  size_t after_one_to_one = 0;
  size_t after_speed_limit = 0;
  size_t after_min_speed = 0;
  size_t after_support = 0;   // = kept: points with a defined velocity
  float reference_velocity[3] = {0, 0, 0};  // subtracted from every vector (reference != absolute)
  size_t kept() const { return after_support; }
};

}  // namespace actiond::flow
