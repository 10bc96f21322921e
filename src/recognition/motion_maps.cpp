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

// The element of rank n / 2 of v (the median; v not empty), exactly as nth_element finds it, but
// in two passes: a histogram of 256 value ranges finds the range holding that rank, and
// nth_element runs on that range's few values only (`in`: scratch). Selection over all of a
// 2,000-point cloud, three times a frame, was most of the descriptor's time.
float median(const std::vector<float>& v, std::vector<float>& in) {
  const size_t n = v.size(), rank = n / 2;
  float lo = v[0], hi = v[0];
  for (float x : v) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!(hi > lo)) return lo;
  constexpr int kBins = 256;
  // bin(x) never decreases with x, so every value in a lower bin is <= every value in a higher one.
  const float scale = float(kBins) / (hi - lo);
  if (!std::isfinite(scale)) {  // a spread too small to divide: select among all values
    in = v;
    auto mid = in.begin() + std::ptrdiff_t(rank);
    std::nth_element(in.begin(), mid, in.end());
    return *mid;
  }
  auto bin = [&](float x) { return std::min(kBins - 1, int((x - lo) * scale)); };
  int count[kBins] = {};
  for (float x : v) ++count[bin(x)];
  size_t below = 0;
  int b = 0;
  while (below + size_t(count[b]) <= rank) below += size_t(count[b++]);
  in.clear();
  for (float x : v)
    if (bin(x) == b) in.push_back(x);
  auto mid = in.begin() + std::ptrdiff_t(rank - below);
  std::nth_element(in.begin(), mid, in.end());
  return *mid;
}

int cell_of(float u, float half, int n) { return std::clamp(int((u + half) / (2 * half) * float(n)), 0, n - 1); }

}  // namespace

void MotionMapDescriptor::reserve(size_t points) {
  x_.reserve(points), y_.reserve(points), z_.reserve(points), scratch_.reserve(points);
  maps_.reserve(size_t(map_cells())), prev_.reserve(size_t(map_cells()));
}

bool MotionMapDescriptor::compute(const flow::FlowCloud& cloud, const Eigen::Vector2f& fwd, float* out) {
  const int nm = map_cells();
  std::fill(out, out + size(), 0.f);
  const PointCloud& pc = cloud.points;
  // Box frame: x lateral = forward x up, y forward (away from the camera with ground axes), z up.
  const Eigen::Vector2f lat(fwd.y(), -fwd.x());
  // A person's cloud grows as they come closer: with headroom, not at each new largest cloud.
  if (x_.capacity() < cloud.size()) reserve(cloud.size() + cloud.size() / 2);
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
  for (int a = 0; a < 3; ++a) c[a] = median(a == 0 ? x_ : a == 1 ? y_ : z_, scratch_);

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
