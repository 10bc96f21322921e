#pragma once
// Depth + registered colour to an organised XYZRGB cloud in the camera frame (thesis 3.1: the
// detector works on the Kinect's point cloud). Invalid depth becomes NaN; buffers are reused.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/params.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace actiond::perception {

// A rectangle of cloud points: columns c0..c1 and rows r0..r1, inclusive.
struct ImageBox {
  int c0 = 0, r0 = 0, c1 = -1, r1 = -1;
};

class CloudBuilder {
 public:
  // `intrinsics` describe the depth image at its full resolution.
  CloudBuilder(const CameraIntrinsics& intrinsics, const CloudParams& params = {});

  // The cloud of `frame`: organised, (roi_width / stride) x (roi_height / stride) points; a
  // frame without colour gives grey points. Throws InputError when the depth size does not
  // match the intrinsics or colour does not match depth (a wrong file, not a hot-loop case).
  const PointCloud& build(const Frame& frame);
  // The same cloud, but only the points inside `boxes` are computed; every other point is NaN.
  // The detector needs full-resolution points only where people may be (the clusters' image
  // boxes, a few percent of the image), so the stage builds those: the cost follows the people,
  // not the image. Only the boxes of the previous call are reset, so the call costs nothing
  // outside the boxes either.
  const PointCloud& build(const Frame& frame, std::span<const ImageBox> boxes);
  const PointCloud& cloud() const { return cloud_; }
  // Pixel (column, row) in the full image of point i of the cloud.
  int pixel_col(size_t i) const { return x0_ + int(i % cloud_.width) * stride_; }
  int pixel_row(size_t i) const { return y0_ + int(i / cloud_.width) * stride_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }

  // How build() unprojects, for code that reads the depth image itself (VoxelFilter's depth
  // path): point (row, col) of the cloud is pixel (first_row() + row * stride(), first_col() +
  // col * stride()), z = raw * unit, x = ray_x()[col] * z, y = ray_y()[row] * z, valid when
  // raw_min <= raw <= raw_max of raw_range(unit).
  struct RawRange {
    uint32_t min = 1, max = 0;
  };
  RawRange raw_range(float unit) const;
  std::span<const float> ray_x() const { return ray_x_; }
  std::span<const float> ray_y() const { return ray_y_; }
  int first_col() const { return x0_; }
  int first_row() const { return y0_; }
  int stride() const { return stride_; }
  // Throws InputError when the frame does not fit the intrinsics (build() checks it too).
  void check(const Frame& frame) const;

 private:
  CameraIntrinsics intrinsics_;
  CloudParams params_;
  int x0_ = 0, y0_ = 0, stride_ = 1;
  std::vector<float> ray_x_, ray_y_;  // (u - cx) / fx per column, (v - cy) / fy per row
  void build_rows(const Frame& frame, const ImageBox& box);
  PointCloud cloud_;
  std::vector<ImageBox> built_;  // the points computed by the last call (build(): the whole cloud)
};

}  // namespace actiond::perception
