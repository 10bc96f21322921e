#pragma once
// Pinhole intrinsics of a depth camera (colour is registered to depth, so one model serves both).
#include <Eigen/Core>

namespace actiond {

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;

  // Camera frame as the sensor gives it: x right, y down, z forward (metres).
  Eigen::Vector3f unproject(float u, float v, float z) const {
    return {static_cast<float>((u - cx) * z / fx), static_cast<float>((v - cy) * z / fy), z};
  }
  // Pixel coordinates (u, v) of a point with z > 0.
  Eigen::Vector2f project(const Eigen::Vector3f& p) const {
    return {static_cast<float>(fx * p.x() / p.z() + cx), static_cast<float>(fy * p.y() / p.z() + cy)};
  }
  // The same camera at another resolution (pixel centres stay on the same rays).
  CameraIntrinsics scaled(int new_width, int new_height) const {
    const double sx = double(new_width) / width, sy = double(new_height) / height;
    return {new_width, new_height, fx * sx, fy * sy, (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5};
  }
  bool valid() const { return width > 0 && height > 0 && fx > 0 && fy > 0; }
  bool operator==(const CameraIntrinsics&) const = default;
};

}  // namespace actiond
