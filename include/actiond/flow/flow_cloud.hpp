#pragma once
// The annotated cloud of thesis 5.3.2: the current person cloud with, per point, the velocity from
// its correspondence in the previous frame. Structure of arrays, aligned with the current cloud.
#include "actiond/core/point_cloud.hpp"

#include <cstdint>
#include <vector>

namespace actiond::flow {

struct FlowCloud {
  PointCloud points;             // x y z r g b of the current cloud (z up: the ground frame)
  std::vector<float> vx, vy, vz;  // velocity, m/s (0 where !defined)
  std::vector<float> pvx, pvy, pvz;  // the matched previous point's own velocity (previous frame)
  std::vector<float> norm;          // |v|, m/s
  std::vector<uint8_t> defined;     // 1: the point has a kept correspondence
  float dt = 0;                     // seconds between the two clouds

  size_t size() const { return points.size(); }
  void resize(size_t n) {
    points.resize(n);
    for (auto* v : {&vx, &vy, &vz, &pvx, &pvy, &pvz, &norm}) v->assign(n, 0.f);
    defined.assign(n, 0);
  }
  void reserve(size_t n) {
    points.reserve(n);
    for (auto* v : {&vx, &vy, &vz, &pvx, &pvy, &pvz, &norm}) v->reserve(n);
    defined.reserve(n);
  }
  Eigen::Vector3f velocity(size_t i) const { return {vx[i], vy[i], vz[i]}; }
  // The thesis's "final point": where point i is after one dt at its velocity (for drawing).
  Eigen::Vector3f final_point(size_t i) const { return points.point(i) + dt * velocity(i); }
  size_t defined_count() const {
    size_t n = 0;
    for (uint8_t d : defined) n += d;
    return n;
  }
};

}  // namespace actiond::flow
