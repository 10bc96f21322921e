#include "actiond/tracking/appearance.hpp"

#include <utility>

namespace actiond::tracking {

void Appearance::blend(const Appearance& other, float rate) {
  upper.blend(other.upper, rate);
  lower.blend(other.lower, rate);
  if (other.height > 0) height = height > 0 ? height + rate * (other.height - height) : other.height;
}

void describe_appearance(const PointCloud& pts, float height, Appearance& out) {
  out.upper.clear(), out.lower.clear();
  out.height = height;
  const float knee = 0.1f * height, hip = 0.5f * height, shoulder = 0.82f * height;
  for (size_t i = 0; i < pts.size(); ++i) {
    const float z = pts.z[i];
    if (z >= hip && z < shoulder)
      out.upper.add(pts.r[i], pts.g[i], pts.b[i]);
    else if (z >= knee && z < hip)
      out.lower.add(pts.r[i], pts.g[i], pts.b[i]);
  }
  out.upper.normalise(), out.lower.normalise();
}

float appearance_distance(const Appearance& a, const Appearance& b) {
  float sum = 0;
  int parts = 0;
  for (auto [p, q] : {std::pair{&a.upper, &b.upper}, std::pair{&a.lower, &b.lower}})
    if (!p->empty() && !q->empty()) sum += perception::histogram_distance(*p, *q), ++parts;
  return parts ? sum / float(parts) : 1.0f;
}

}  // namespace actiond::tracking
