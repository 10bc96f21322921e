#include "actiond/flow/masked_cloud.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::flow {

void MaskedCloudBuilder::build(const DepthImage& depth, const ColorImage& color, const CameraIntrinsics& intrinsics,
                               const uint8_t* mask, float leaf, PointCloud& out, float min_z, float max_z) {
  out.clear();
  keyed_.clear();
  offsets_.clear();
  pixels_.clear();
  const bool has_color = !color.empty() && color.width == depth.width && color.height == depth.height;
  const float inv = leaf > 0 ? 1.f / leaf : 0.f;
  // Pixel -> voxel key; a leaf <= 0 keys each pixel by itself.
  for (int row = 0; row < depth.height; ++row)
    for (int col = 0; col < depth.width; ++col) {
      const uint32_t pix = uint32_t(row * depth.width + col);
      if (!mask[pix] || depth.data[pix] == 0) continue;
      const float z = depth.data[pix] * depth.unit_m;
      if (z < min_z || z > max_z) continue;
      uint64_t key = pix;
      if (leaf > 0) {
        const Eigen::Vector3f p = intrinsics.unproject(float(col), float(row), z);
        constexpr int64_t off = int64_t(1) << 20, m = (int64_t(1) << 21) - 1;
        const auto c = [&](float v) { return uint64_t((int64_t(std::floor(v * inv)) + off) & m); };
        key = (c(p.x()) << 42) | (c(p.y()) << 21) | c(p.z());
      }
      keyed_.emplace_back(key, pix);
    }
  std::sort(keyed_.begin(), keyed_.end());
  for (size_t k = 0; k < keyed_.size();) {
    size_t e = k + 1;
    while (e < keyed_.size() && keyed_[e].first == keyed_[k].first) ++e;
    Eigen::Vector3d s = Eigen::Vector3d::Zero(), rgb = Eigen::Vector3d::Zero();
    offsets_.push_back(uint32_t(pixels_.size()));
    for (size_t q = k; q < e; ++q) {
      const uint32_t pix = keyed_[q].second;
      const int row = int(pix) / depth.width, col = int(pix) % depth.width;
      s += intrinsics.unproject(float(col), float(row), depth.data[pix] * depth.unit_m).cast<double>();
      if (has_color) {
        const uint8_t* c = &color.data[size_t(pix) * 3];
        rgb += Eigen::Vector3d(c[0], c[1], c[2]);
      }
      pixels_.push_back(pix);
    }
    const double n = double(e - k);
    s /= n;
    if (has_color) rgb /= n; else rgb.setConstant(128);
    out.push_back(float(s.x()), float(s.y()), float(s.z()), uint8_t(std::lround(rgb.x())),
                  uint8_t(std::lround(rgb.y())), uint8_t(std::lround(rgb.z())));
    k = e;
  }
  offsets_.push_back(uint32_t(pixels_.size()));
}

void camera_to_up_frame(PointCloud& cloud) {
  for (size_t i = 0; i < cloud.size(); ++i) {
    const float y = cloud.y[i], z = cloud.z[i];
    cloud.y[i] = z, cloud.z[i] = -y;
  }
}

}  // namespace actiond::flow
