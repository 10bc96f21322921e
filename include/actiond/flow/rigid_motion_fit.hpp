#pragma once
// Least-squares rigid motion of a flow field: v = w x (p - c) + t, with c the centroid of the
// points. Used to check real flow (a person turning must give one consistent rotation) and to
// describe a person's bulk motion.
#include "actiond/flow/flow_cloud.hpp"

#include <Eigen/Core>

namespace actiond::flow {

struct RigidMotion {
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // angular velocity, rad/s (direction = axis)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  // velocity of the centroid, m/s
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  // centroid of the defined points, m
  double rms_residual = 0;  // m/s, sqrt(mean |v - (w x (p - c) + t)|^2)
  double rms_speed = 0;     // m/s, sqrt(mean |v|^2) (to judge the residual)
  size_t points = 0;        // defined points used
};

// Fits the defined vectors of `flow` (0 points: all zero). Ill-conditioned rotation (fewer than
// 3 points or a degenerate spread) gives w = 0 and t = the mean velocity.
RigidMotion fit_rigid_motion(const FlowCloud& flow);

}  // namespace actiond::flow
