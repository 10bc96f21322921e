#pragma once
// Voxel occupancy change detection (thesis 5.2, PCL's OctreePointCloudChangeDetector): a current
// point "moved" when its voxel held no point of the previous cloud.
#include "actiond/core/point_cloud.hpp"
#include "actiond/flow/voxel_hash.hpp"

#include <cstdint>
#include <vector>

namespace actiond::flow {

// changed[i] = 1 for the points of `cur` in voxels that `prev_occupancy` (built on the previous
// cloud with the change-detection voxel size) does not occupy. Returns how many changed.
size_t detect_changes(const VoxelHash& prev_occupancy, const PointCloud& cur, std::vector<uint8_t>& changed);

}  // namespace actiond::flow
