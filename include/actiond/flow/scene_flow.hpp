#pragma once
// The flow of every tracked person: one PersonFlow per track id, forgotten when the track has
// not been seen for `forget_after` seconds (its storage, map node included, is kept for the next
// new track: people who come and go cost no allocation once the pool has grown).
#include "actiond/flow/person_flow.hpp"

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

namespace actiond::flow {

class SceneFlow {
 public:
  explicit SceneFlow(const FlowParams& params = {});

  // The flow of track `id` from its previous cloud to `cloud` at time t (seconds).
  FlowStats compute(uint32_t id, const PointCloud& cloud, double t);
  // The last flow of a track, or nullptr when the track is unknown.
  const FlowCloud* flow(uint32_t id) const;
  const PersonFlow* person(uint32_t id) const;
  // Forgets the tracks last seen before t - forget_after. Call once per frame.
  void forget_stale(double t);
  size_t tracks() const { return tracks_.size(); }

 private:
  void reserve_all(size_t points, size_t cells);

  FlowParams params_;
  using Tracks = std::unordered_map<uint32_t, std::unique_ptr<PersonFlow>>;
  Tracks tracks_;
  std::vector<Tracks::node_type> spare_;  // forgotten tracks, buffers kept
  size_t reserved_ = 0, reserved_cells_ = 0;  // points and grid cells every PersonFlow has room for
};

}  // namespace actiond::flow
