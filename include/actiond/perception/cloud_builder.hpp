#pragma once
// Depth + registered colour to an organised XYZRGB cloud in the camera frame (thesis 3.1: the
// detector works on the Kinect's point cloud). Invalid depth becomes NaN; buffers are reused.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/params.hpp"

#include <vector>

namespace actiond::perception {

class CloudBuilder {
 public:
  // `intrinsics` describe the depth image at its full resolution.
  CloudBuilder(const CameraIntrinsics& intrinsics, const CloudParams& params = {});

  // The cloud of `frame`: organised, (roi_width / stride) x (roi_height / stride) points; a
  // frame without colour gives grey points. Throws InputError when the depth size does not
  // match the intrinsics or colour does not match depth (a wrong file, not a hot-loop case).
  const PointCloud& build(const Frame& frame);
  const PointCloud& cloud() const { return cloud_; }
  // Pixel (column, row) in the full image of point i of the cloud.
  int pixel_col(size_t i) const { return x0_ + int(i % cloud_.width) * stride_; }
  int pixel_row(size_t i) const { return y0_ + int(i / cloud_.width) * stride_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }

 private:
  CameraIntrinsics intrinsics_;
  CloudParams params_;
  int x0_ = 0, y0_ = 0, stride_ = 1;
  std::vector<float> ray_x_, ray_y_;  // (u - cx) / fx per column, (v - cy) / fy per row
  PointCloud cloud_;
};

}  // namespace actiond::perception
