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
};

}  // namespace actiond::flow
