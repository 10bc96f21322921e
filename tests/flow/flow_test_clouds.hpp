#pragma once
// Small synthetic clouds for the flow tests: a textured grid patch with a random colour per point.
#include "actiond/core/point_cloud.hpp"

#include <Eigen/Core>

#include <random>

namespace actiond::flow::test {

// A w x h grid in the x-z plane (y = depth), spacing `step`, random colours from `seed`.
inline PointCloud textured_patch(int w, int h, float step, unsigned seed, Eigen::Vector3f origin = {0, 2, 0}) {
  PointCloud c;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> col(0, 255);
  for (int i = 0; i < w; ++i)
    for (int j = 0; j < h; ++j)
      c.push_back(origin.x() + i * step, origin.y(), origin.z() + j * step, uint8_t(col(rng)), uint8_t(col(rng)),
                  uint8_t(col(rng)));
  return c;
}

inline PointCloud moved(const PointCloud& c, const Eigen::Vector3f& d) {
  PointCloud m = c;
  for (size_t i = 0; i < m.size(); ++i) m.x[i] += d.x(), m.y[i] += d.y(), m.z[i] += d.z();
  return m;
}

inline PointCloud jittered(const PointCloud& c, float sigma, unsigned seed) {
  PointCloud m = c;
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.f, sigma);
  for (size_t i = 0; i < m.size(); ++i) m.x[i] += n(rng), m.y[i] += n(rng), m.z[i] += n(rng);
  return m;
}

}  // namespace actiond::flow::test
