#include "actiond/flow/correspondence.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::flow {

MatchMode parse_match_mode(const std::string& name) {
  if (name == "one_way") return MatchMode::OneWay;
  if (name == "reciprocal") return MatchMode::Reciprocal;
  throw InputError("flow.match.matching: expected \"one_way\" or \"reciprocal\", got \"" + name + "\"");
}

float Correspondence::speed() const { return std::sqrt(vx * vx + vy * vy + vz * vz); }

template <class Index>
void estimate_correspondences(const Index& prev, const Index& cur, MatchMode mode, float max_dist,
                              const uint8_t* query_mask, MatchScratch& scratch, std::vector<Correspondence>& out,
                              const float* shift) {
  out.clear();
  const float r2 = max_dist * max_dist;
  // Reciprocal: the backward match (previous -> current) of each previous point is computed once,
  // lazily, only for the previous points that some current point chose (-2 = not computed yet).
  std::vector<int32_t>& back = scratch.back;
  if (mode == MatchMode::Reciprocal) reserve_headroom(back, prev.size()), back.assign(prev.size(), -2);
  // The current points are queried in the index's spatial order (consecutive queries then look at
  // the same cells, which stay in cache) and written out in cloud order.
  reserve_headroom(scratch.match, cur.size()), reserve_headroom(scratch.dist2, cur.size());
  scratch.match.assign(cur.size(), -1);
  scratch.dist2.resize(cur.size());
  for (const uint32_t i : cur.order()) {
    if (query_mask && !query_mask[i]) continue;
    float q[Index::kDim];
    std::copy_n(cur.feature(i), Index::kDim, q);
    if (shift) q[0] -= shift[0], q[1] -= shift[1], q[2] -= shift[2];
    float d2 = 0;
    const int32_t j = prev.nearest(q, r2, &d2);
    if (j < 0) continue;
    if (mode == MatchMode::Reciprocal) {
      if (back[size_t(j)] == -2) {
        float b[Index::kDim];
        std::copy_n(prev.feature(size_t(j)), Index::kDim, b);
        if (shift) b[0] += shift[0], b[1] += shift[1], b[2] += shift[2];
        // Only a current point at most as far from j as i can be j's nearest: searching within i's
        // distance (a hair more, for rounding) gives the same answer and prunes most cells.
        back[size_t(j)] = cur.nearest(b, std::min(r2, d2 * (1.f + 1e-5f) + 1e-12f));
      }
      if (back[size_t(j)] != int32_t(i)) continue;
    }
    scratch.match[i] = j, scratch.dist2[i] = d2;
  }
  for (size_t i = 0; i < cur.size(); ++i)
    if (scratch.match[i] >= 0) out.push_back(Correspondence{uint32_t(i), uint32_t(scratch.match[i]), scratch.dist2[i]});
}

template void estimate_correspondences(const ColorPointTree&, const ColorPointTree&, MatchMode, float, const uint8_t*,
                                       MatchScratch&, std::vector<Correspondence>&, const float*);
template void estimate_correspondences(const ColorPointGrid&, const ColorPointGrid&, MatchMode, float, const uint8_t*,
                                       MatchScratch&, std::vector<Correspondence>&, const float*);

}  // namespace actiond::flow
