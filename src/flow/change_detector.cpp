#include "actiond/flow/change_detector.hpp"

#include "actiond/core/headroom.hpp"

namespace actiond::flow {

size_t detect_changes(const VoxelHash& prev_occupancy, const PointCloud& cur, std::vector<uint8_t>& changed) {
  reserve_headroom(changed, cur.size());
  changed.resize(cur.size());
  size_t n = 0;
  for (size_t i = 0; i < cur.size(); ++i) {
    changed[i] = cur.valid(i) && !prev_occupancy.occupied(cur.x[i], cur.y[i], cur.z[i]);
    n += changed[i];
  }
  return n;
}

}  // namespace actiond::flow
