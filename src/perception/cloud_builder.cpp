#include "actiond/perception/cloud_builder.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <limits>
#include <string>

namespace actiond::perception {

CloudBuilder::CloudBuilder(const CameraIntrinsics& intrinsics, const CloudParams& params)
    : intrinsics_(intrinsics), params_(params) {
  if (!intrinsics.valid()) throw InputError("CloudBuilder: invalid camera intrinsics");
  stride_ = std::max(1, params.stride);
  x0_ = std::clamp(params.roi_left, 0, intrinsics.width - 1);
  y0_ = std::clamp(params.roi_top, 0, intrinsics.height - 1);
  const int w =
      params.roi_width > 0 ? std::min(params.roi_width, intrinsics.width - x0_) : intrinsics.width - x0_;
  const int h =
      params.roi_height > 0 ? std::min(params.roi_height, intrinsics.height - y0_) : intrinsics.height - y0_;
  const int cols = (w + stride_ - 1) / stride_, rows = (h + stride_ - 1) / stride_;
  ray_x_.resize(cols);
  ray_y_.resize(rows);
  built_.reserve(64);  // build(frame, boxes): one box per cluster
  for (int c = 0; c < cols; ++c) ray_x_[c] = float((x0_ + c * stride_ - intrinsics.cx) / intrinsics.fx);
  for (int r = 0; r < rows; ++r) ray_y_[r] = float((y0_ + r * stride_ - intrinsics.cy) / intrinsics.fy);
  cloud_.resize(size_t(cols) * rows);
  cloud_.width = cols;
  cloud_.height = rows;
  const float nan = std::numeric_limits<float>::quiet_NaN();  // nothing built yet
  std::fill(cloud_.x.begin(), cloud_.x.end(), nan);
  std::fill(cloud_.y.begin(), cloud_.y.end(), nan);
  std::fill(cloud_.z.begin(), cloud_.z.end(), nan);
}

CloudBuilder::RawRange CloudBuilder::raw_range(float unit) const {
  // Raw-unit limits, so that the inner loops compare integers.
  return {uint32_t(std::max(1.0, params_.min_depth / unit)),
          uint32_t(std::min(65535.0, params_.max_depth / unit))};
}

void CloudBuilder::check(const Frame& frame) const {
  const DepthImage& depth = frame.depth;
  if (depth.width != intrinsics_.width || depth.height != intrinsics_.height ||
      depth.data.size() != size_t(depth.width) * depth.height)
    throw InputError("CloudBuilder: depth image is " + std::to_string(depth.width) + "x" +
                     std::to_string(depth.height) + ", expected " + std::to_string(intrinsics_.width) + "x" +
                     std::to_string(intrinsics_.height) + " (the camera intrinsics)");
  const bool has_color = !frame.color.empty();
  if (has_color && (frame.color.width != depth.width || frame.color.height != depth.height ||
                    frame.color.data.size() != depth.data.size() * 3))
    throw InputError("CloudBuilder: colour image size does not match the depth image");
}

const PointCloud& CloudBuilder::build(const Frame& frame) {
  check(frame);
  const ImageBox all{0, 0, cloud_.width - 1, cloud_.height - 1};
  build_rows(frame, all);
  built_.assign(1, all);
  return cloud_;
}

const PointCloud& CloudBuilder::build(const Frame& frame, std::span<const ImageBox> boxes) {
  check(frame);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const ImageBox& b : built_)
    for (int r = b.r0; r <= b.r1; ++r) {
      const size_t base = size_t(r) * size_t(cloud_.width);
      std::fill(cloud_.x.begin() + base + b.c0, cloud_.x.begin() + base + b.c1 + 1, nan);
      std::fill(cloud_.y.begin() + base + b.c0, cloud_.y.begin() + base + b.c1 + 1, nan);
      std::fill(cloud_.z.begin() + base + b.c0, cloud_.z.begin() + base + b.c1 + 1, nan);
    }
  built_.clear();
  for (ImageBox b : boxes) {
    b.c0 = std::max(b.c0, 0), b.r0 = std::max(b.r0, 0);
    b.c1 = std::min(b.c1, cloud_.width - 1), b.r1 = std::min(b.r1, cloud_.height - 1);
    if (b.c0 > b.c1 || b.r0 > b.r1) continue;
    build_rows(frame, b);
    built_.push_back(b);  // grows to the most boxes seen, then allocates no more
  }
  return cloud_;
}

void CloudBuilder::build_rows(const Frame& frame, const ImageBox& box) {
  const DepthImage& depth = frame.depth;
  const bool has_color = !frame.color.empty();
  const float unit = depth.unit_m;
  const RawRange raw = raw_range(unit);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int cols = cloud_.width;
  for (int r = box.r0; r <= box.r1; ++r) {
    const int v = y0_ + r * stride_;
    const uint16_t* drow = depth.data.data() + size_t(v) * depth.width;
    const uint8_t* crow = has_color ? frame.color.data.data() + size_t(v) * depth.width * 3 : nullptr;
    const size_t base = size_t(r) * cols;
    float* px = cloud_.x.data() + base;
    float* py = cloud_.y.data() + base;
    float* pz = cloud_.z.data() + base;
    uint8_t* pr = cloud_.r.data() + base;
    uint8_t* pg = cloud_.g.data() + base;
    uint8_t* pb = cloud_.b.data() + base;
    const float ry = ray_y_[r];
    for (int c = box.c0; c <= box.c1; ++c) {
      const int u = x0_ + c * stride_;
      const uint32_t d = drow[u];
      if (d < raw.min || d > raw.max) {
        px[c] = py[c] = pz[c] = nan;
      } else {
        const float z = float(d) * unit;
        px[c] = ray_x_[c] * z, py[c] = ry * z, pz[c] = z;
      }
      if (crow) {
        pr[c] = crow[u * 3], pg[c] = crow[u * 3 + 1], pb[c] = crow[u * 3 + 2];
      } else {
        pr[c] = pg[c] = pb[c] = 128;
      }
    }
  }
}

}  // namespace actiond::perception
