#pragma once
// Correspondence rejection (thesis 5.3.2) on correspondences whose velocity is known: optional
// one-to-one, a physical speed limit, the thesis's norm threshold ("simple thresholding": slower
// than min_speed is sensor noise) and its radius-neighbourhood support ("complex thresholding": a
// moving point needs moving neighbours). Counts per stage go to FlowStats.
#include "actiond/core/point_cloud.hpp"
#include "actiond/flow/correspondence.hpp"
#include "actiond/flow/flow_stats.hpp"
#include "actiond/flow/params.hpp"
#include "actiond/flow/voxel_hash.hpp"

#include <vector>

namespace actiond::flow {

class CorrespondenceRejector {
 public:
  // Stage 1 and 2 (before any reference velocity is subtracted: the speed limit is physical).
  void reject_absolute(const RejectionParams& p, std::vector<Correspondence>& corr, FlowStats& stats);
  // Stage 3 and 4 (on the velocities as finally expressed). `cur` is the current cloud.
  void reject_relative(const RejectionParams& p, const PointCloud& cur, std::vector<Correspondence>& corr,
                       FlowStats& stats);
  // Room for up to n correspondences.
  void reserve(size_t n);

 private:
  std::vector<int32_t> best_of_prev_;  // one-to-one: the best correspondence per previous point
  std::vector<float> kx_, ky_, kz_;    // positions of the surviving correspondences
  std::vector<uint8_t> keep_;
  VoxelHash support_hash_;
};

}  // namespace actiond::flow
