#pragma once
// The per-frame descriptor of thesis 6.1: a grid of nx x ny x nz cells around one person's flow
// cloud, and per cell a summary of the velocities of the points in it.
//
// Frame: the cloud is in the ground frame (z up). The grid is centred on the cloud's horizontal
// centroid and spans its vertical extent; with facing = "cloud" its horizontal axes are turned to
// the person (view invariance, thesis 7.1): the shoulder line is the major principal axis of the
// horizontal point spread, and "forward" is the perpendicular pointing to the side the camera
// sees. That side is found from the cloud alone: the visible surface of a body bulges towards the
// camera, so the point offset along forward falls with the squared lateral offset (regression
// slope < 0). When the spread is nearly round the previous frame's facing is kept.
// Velocities are turned into the same frame (x lateral, y forward, z up).
//
// Per cell (thesis 6.1.2 and 6.3): mean velocity (3 values); median velocity (3, component-wise);
// or kinematic (15): mean velocity, min/max/mean divergence, min/max/mean of each curl component.
// Derivatives come from a least-squares fit v = v0 + J (p - c) on the cell's points; min, max and
// mean are over the fits in the cell's octants (falling back to the whole cell's fit when no
// octant has enough points). Only points with a kept correspondence (FlowCloud::defined) give
// velocities. An empty cell, or one without defined points, has zeros (explicit: zero flow);
// with occupancy on, one more value per cell (after all cells) is the fraction of the cloud's
// points in it, times occupancy_weight, so an empty cell is told apart from a still one.
// features = "dmm": the frame's depth-motion-map terms instead (MotionMapDescriptor, same axes).
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/recognition/motion_maps.hpp"
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

#include <vector>

namespace actiond::recognition {

class VoxelDescriptor {
 public:
  explicit VoxelDescriptor(const DescriptorParams& params);

  int cells() const { return params_.nx * params_.ny * params_.nz; }
  int values_per_cell() const { return params_.features == Features::kinematic ? 15 : 3; }
  int size() const {
    if (params_.features == Features::dmm) return maps_.size();
    return cells() * values_per_cell() + (params_.occupancy ? cells() : 0);
  }
  const DescriptorParams& params() const { return params_; }
  // Whether compute() reads the points' velocities (the 3D flow) or only their positions (dmm):
  // the pipeline computes the flow only for a descriptor that reads it (thesis chapter 5's flow is
  // 2.7 of the 4.3 ms of a 3-person frame).
  static bool reads_velocities(const DescriptorParams& p) { return p.features != Features::dmm; }

  // Writes size() values to `out`. Returns false (and zeros) when the cloud has fewer than
  // min_points valid points. Allocates nothing after the first clouds (buffers are reused).
  bool compute(const flow::FlowCloud& cloud, float* out);
  bool compute(const flow::FlowCloud& cloud, Eigen::VectorXf& out) {
    out.resize(size());
    return compute(cloud, out.data());
  }
  // Room for clouds of up to `points` points (compute grows its buffers with headroom itself).
  void reserve(size_t points);
  // Facing of the last computed cloud: angle of the forward axis from ground x, radians.
  float facing_yaw() const { return yaw_; }

 private:
  void cell_kinematics(int first, int last, const Eigen::Vector3f& lo, const Eigen::Vector3f& size,
                       float* out) const;

  DescriptorParams params_;
  MotionMapDescriptor maps_;  // features = "dmm" only
  float yaw_ = 0.f;
  bool have_yaw_ = false;
  // Per valid point, in the person frame; sorted by cell through order_.
  std::vector<Eigen::Vector3f> p_, v_;
  std::vector<uint8_t> def_;
  std::vector<int> cell_, order_, start_, fill_;
  std::vector<float> scratch_;
  mutable std::vector<int> oct_idx_, oct_code_;
};

}  // namespace actiond::recognition
