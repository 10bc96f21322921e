#include "actiond/recognition/motion_maps.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::recognition {

MotionMapDescriptor::MotionMapDescriptor(const DescriptorParams& p)
    : nx_(std::max(1, p.nx)),
      ny_(std::max(1, p.ny)),
      nz_(std::max(1, p.nz)),
      min_points_(p.min_points),
      occupancy_(p.occupancy),
      occupancy_weight_(float(p.occupancy_weight)),
      motion_threshold_(float(p.motion_threshold)) {}

namespace {

// Median of v (reorders it); v not empty.
float median(std::vector<float>& v) {
  auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

int cell_of(float u, float half, int n) { return std::clamp(int((u + half) / (2 * half) * float(n)), 0, n - 1); }

}  // namespace

bool MotionMapDescriptor::compute(const flow::FlowCloud& cloud, const Eigen::Vector2f& fwd, float* out) {
  const int nm = map_cells();
  std::fill(out, out + size(), 0.f);
  const PointCloud& pc = cloud.points;
  // Box frame: x lateral = forward x up, y forward (away from the camera with ground axes), z up.
  const Eigen::Vector2f lat(fwd.y(), -fwd.x());
  x_.clear(), y_.clear(), z_.clear();
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!std::isfinite(pc.x[i]) || !std::isfinite(pc.y[i]) || !std::isfinite(pc.z[i])) continue;
    x_.push_back(pc.x[i] * lat.x() + pc.y[i] * lat.y());
    y_.push_back(pc.x[i] * fwd.x() + pc.y[i] * fwd.y());
    z_.push_back(pc.z[i]);
  }
  const int n = int(x_.size());
  if (n < min_points_) return false;
  float c[3];
  for (int a = 0; a < 3; ++a) {
    scratch_ = a == 0 ? x_ : a == 1 ? y_ : z_;
    c[a] = median(scratch_);
  }

  // Z-buffers: the largest "height above the far side" along each projection ray.
  maps_.assign(size_t(nm), 0.f);
  float* front = maps_.data();
  float* side = front + nx_ * nz_;
  float* top = side + ny_ * nz_;
  for (int i = 0; i < n; ++i) {
    const float u = x_[size_t(i)] - c[0], v = y_[size_t(i)] - c[1], w = z_[size_t(i)] - c[2];
    const int ix = cell_of(u, kHalfWidth, nx_), iy = cell_of(v, kHalfDepth, ny_), iz = cell_of(w, kHalfHeight, nz_);
    const float near = std::clamp((kHalfDepth - v) / (2 * kHalfDepth), 0.f, 1.f);  // towards the camera
    const float right = std::clamp((u + kHalfWidth) / (2 * kHalfWidth), 0.f, 1.f);
    const float up = std::clamp((w + kHalfHeight) / (2 * kHalfHeight), 0.f, 1.f);
    float& f = front[iz * nx_ + ix];
    float& s = side[iz * ny_ + iy];
    float& t = top[iy * nx_ + ix];
    f = std::max(f, near), s = std::max(s, right), t = std::max(t, up);
  }

  if (have_prev_)
    for (int k = 0; k < nm; ++k) {
      const float d = std::abs(maps_[size_t(k)] - prev_[size_t(k)]);
      out[k] = d >= motion_threshold_ ? d : 0.f;
    }
  if (occupancy_)
    for (int k = 0; k < nm; ++k) out[nm + k] = occupancy_weight_ * maps_[size_t(k)];
  prev_.swap(maps_);
  have_prev_ = true;
  return true;
}

}  // namespace actiond::recognition
