#include "actiond/recognition/temporal_pyramid.hpp"

#include <algorithm>

namespace actiond::recognition {

int pooled_size(const WindowParams& w, int frame_dim) {
  if (w.pooling != Pooling::pyramid) return frame_dim * w.length;
  return frame_dim * ((1 << std::max(1, w.pyramid_levels)) - 1);
}

void pool_sequence(const WindowParams& w, int d, const Eigen::VectorXf& seq, Eigen::VectorXf& out) {
  if (w.pooling != Pooling::pyramid) {
    out = seq;
    return;
  }
  const int L = w.length, levels = std::max(1, w.pyramid_levels);
  out.resize(pooled_size(w, d));
  out.setZero();
  int block = 0;
  for (int l = 0; l < levels; ++l) {
    const int parts = 1 << l;
    for (int p = 0; p < parts; ++p, ++block) {
      // Frames [first, last) of part p; a part never empty (at least one frame when parts > L).
      int first = p * L / parts, last = std::max(first + 1, (p + 1) * L / parts);
      first = std::min(first, L - 1), last = std::min(last, L);
      auto o = out.segment(Eigen::Index(block) * d, d);
      for (int f = first; f < last; ++f) o += seq.segment(Eigen::Index(f) * d, d);
      o /= float(last - first);
    }
  }
}

}  // namespace actiond::recognition
