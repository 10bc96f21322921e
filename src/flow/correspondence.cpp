#include "actiond/flow/correspondence.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::flow {

MatchMode parse_match_mode(const std::string& name) {
  if (name == "one_way") return MatchMode::OneWay;
  if (name == "reciprocal") return MatchMode::Reciprocal;
  throw InputError("flow.match.matching: expected \"one_way\" or \"reciprocal\", got \"" + name + "\"");
}

float Correspondence::speed() const { return std::sqrt(vx * vx + vy * vy + vz * vz); }

void estimate_correspondences(const ColorPointTree& prev, const ColorPointTree& cur, MatchMode mode,
                              float max_dist, const uint8_t* query_mask, std::vector<int32_t>& back,
                              std::vector<Correspondence>& out, const float* shift) {
  out.clear();
  const float r2 = max_dist * max_dist;
  // Reciprocal: the backward match (previous -> current) of each previous point is computed once,
  // lazily, only for the previous points that some current point chose (-2 = not computed yet).
  if (mode == MatchMode::Reciprocal) back.assign(prev.size(), -2);
  for (size_t i = 0; i < cur.size(); ++i) {
    if (query_mask && !query_mask[i]) continue;
    float q[ColorPointTree::kDim];
    std::copy_n(cur.feature(i), ColorPointTree::kDim, q);
    if (!std::isfinite(q[2])) continue;
    if (shift) q[0] -= shift[0], q[1] -= shift[1], q[2] -= shift[2];
    float d2 = 0;
    const int32_t j = prev.nearest(q, r2, &d2);
    if (j < 0) continue;
    if (mode == MatchMode::Reciprocal) {
      if (back[j] == -2) {
        float b[ColorPointTree::kDim];
        std::copy_n(prev.feature(j), ColorPointTree::kDim, b);
        if (shift) b[0] += shift[0], b[1] += shift[1], b[2] += shift[2];
        back[j] = cur.nearest(b, r2);
      }
      if (back[j] != int32_t(i)) continue;
    }
    out.push_back(Correspondence{uint32_t(i), uint32_t(j), d2});
  }
}

}  // namespace actiond::flow
