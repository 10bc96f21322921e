#include "actiond/flow/correspondence_rejector.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>

namespace actiond::flow {

void CorrespondenceRejector::reject_absolute(const RejectionParams& p, std::vector<Correspondence>& corr,
                                             FlowStats& stats) {
  if (p.enabled && p.one_to_one && !corr.empty()) {
    // The thesis notes its k = 1 matcher "does not discard duplicate match indices" (PCL's
    // CorrespondenceRejectorOneToOne): keep the closest current point per previous point.
    uint32_t max_prev = 0;
    for (const auto& c : corr) max_prev = std::max(max_prev, c.prev);
    reserve_headroom(best_of_prev_, size_t(max_prev) + 1);
    best_of_prev_.assign(size_t(max_prev) + 1, -1);
    for (size_t k = 0; k < corr.size(); ++k) {
      int32_t& b = best_of_prev_[corr[k].prev];
      if (b < 0 || corr[k].dist2 < corr[size_t(b)].dist2) b = int32_t(k);
    }
    size_t w = 0;
    for (size_t k = 0; k < corr.size(); ++k)
      if (best_of_prev_[corr[k].prev] == int32_t(k)) corr[w++] = corr[k];
    corr.resize(w);
  }
  stats.after_one_to_one = corr.size();
  if (p.enabled) {
    const float max2 = float(p.max_speed * p.max_speed);
    std::erase_if(corr, [&](const Correspondence& c) { return c.vx * c.vx + c.vy * c.vy + c.vz * c.vz > max2; });
  }
  stats.after_speed_limit = corr.size();
}

void CorrespondenceRejector::reserve(size_t n) {
  best_of_prev_.reserve(n), kx_.reserve(n), ky_.reserve(n), kz_.reserve(n), keep_.reserve(n);
  support_hash_.reserve(n);
}

void CorrespondenceRejector::reject_relative(const RejectionParams& p, const PointCloud& cur,
                                             std::vector<Correspondence>& corr, FlowStats& stats) {
  if (p.enabled && p.min_speed > 0) {
    const float min2 = float(p.min_speed * p.min_speed);
    std::erase_if(corr, [&](const Correspondence& c) { return c.vx * c.vx + c.vy * c.vy + c.vz * c.vz < min2; });
  }
  stats.after_min_speed = corr.size();
  if (p.enabled && p.support_radius > 0 && p.min_support > 0 && !corr.empty()) {
    // Support: moving points come in patches (a hand, an arm); an isolated fast vector is a
    // wrong match or depth noise at an edge.
    const size_t n = corr.size();
    for (auto* v : {&kx_, &ky_, &kz_}) reserve_headroom(*v, n);
    reserve_headroom(keep_, n);
    kx_.resize(n), ky_.resize(n), kz_.resize(n), keep_.resize(n);
    for (size_t k = 0; k < n; ++k) kx_[k] = cur.x[corr[k].cur], ky_[k] = cur.y[corr[k].cur], kz_[k] = cur.z[corr[k].cur];
    const float r = float(p.support_radius), r2 = r * r;
    // Cells of twice the radius: the ball lies in the 8 cells nearest to its centre. Counting
    // stops at min_support.
    support_hash_.build(kx_.data(), ky_.data(), kz_.data(), n, 2 * r);
    for (size_t k = 0; k < n; ++k) {
      int support = 0;
      support_hash_.visit_within_half_cell(kx_[k], ky_[k], kz_[k], [&](uint32_t o) {
        const float dx = kx_[o] - kx_[k], dy = ky_[o] - ky_[k], dz = kz_[o] - kz_[k];
        support += (o != k && dx * dx + dy * dy + dz * dz <= r2);
        return support < p.min_support;
      });
      keep_[k] = support >= p.min_support;
    }
    size_t w = 0;
    for (size_t k = 0; k < n; ++k)
      if (keep_[k]) corr[w++] = corr[k];
    corr.resize(w);
  }
  stats.after_support = corr.size();
}

}  // namespace actiond::flow
