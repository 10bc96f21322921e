#pragma once
// Correspondence estimation between the previous and the current person cloud (thesis 5.3.1):
// one-way nearest neighbour (k = 1, current -> previous) or reciprocal (both directions,
// intersected; the thesis's choice, PCL's determineReciprocalCorrespondences).
#include "actiond/flow/color_point_grid.hpp"
#include "actiond/flow/color_point_tree.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace actiond::flow {

enum class MatchMode { OneWay, Reciprocal };
// "one_way" or "reciprocal"; anything else is an InputError naming the value.
MatchMode parse_match_mode(const std::string& name);

struct Correspondence {
  uint32_t cur = 0, prev = 0;  // indices in the current and previous cloud
  float dist2 = 0;             // squared 6-D distance
  float vx = 0, vy = 0, vz = 0;  // velocity, m/s (filled by the flow calculator)
  float speed() const;
};

// Reused storage of estimate_correspondences (no allocation once grown).
struct MatchScratch {
  std::vector<int32_t> back;   // reciprocal: previous point -> its nearest current point
  std::vector<int32_t> match;  // current point -> its kept previous point, or -1
  std::vector<float> dist2;    // current point -> the squared 6-D distance of that match
};

// Finds correspondences for the valid current points whose `query_mask` entry is non-zero (all
// points when `query_mask` is null). Output ordered by `cur`.
// `shift` (metres, may be null) is a predicted displacement from the previous to the current
// cloud: current points are looked up at p - shift and previous points at q + shift, so that a
// body that moved by about `shift` is matched as if it had not (the velocity is still computed
// from the true positions). `Index` is ColorPointTree or ColorPointGrid (the same exact search).
template <class Index>
void estimate_correspondences(const Index& prev, const Index& cur, MatchMode mode, float max_dist,
                              const uint8_t* query_mask, MatchScratch& scratch, std::vector<Correspondence>& out,
                              const float* shift = nullptr);

}  // namespace actiond::flow
