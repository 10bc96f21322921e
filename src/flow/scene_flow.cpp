#include "actiond/flow/scene_flow.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::flow {

SceneFlow::SceneFlow(const FlowParams& params) : params_(params) {
  PersonFlow check(params_);  // unknown option names fail here, not at the first person
  (void)check;
  // Warm capacity (core/headroom.hpp): kWarmPeople flows in the pool, each with room for
  // kWarmPoints points and the search grid of a person's box (2 x 2 x 2.2 m, arms out).
  const double cell = params_.match.grid_cell;
  reserved_ = kWarmPoints;
  reserved_cells_ = size_t(std::ceil(2.0 / cell) * std::ceil(2.0 / cell) * std::ceil(2.2 / cell));
  tracks_.reserve(2 * kWarmPeople);
  spare_.reserve(2 * kWarmPeople + 16);  // the pool's own list
  for (uint32_t i = 0; i < uint32_t(kWarmPeople); ++i)
    tracks_.emplace(i, std::make_unique<PersonFlow>(params_)).first->second->reserve(reserved_, reserved_cells_);
  while (!tracks_.empty()) spare_.push_back(tracks_.extract(tracks_.begin()));
}

void SceneFlow::reserve_all(size_t points, size_t cells) {
  reserved_ = std::max(reserved_, points), reserved_cells_ = std::max(reserved_cells_, cells);
  for (auto& [id, pf] : tracks_) pf->reserve(reserved_, reserved_cells_);
  for (auto& node : spare_) node.mapped()->reserve(reserved_, reserved_cells_);
}

FlowStats SceneFlow::compute(uint32_t id, const PointCloud& cloud, double t) {
  // Every track's buffers are kept at the largest cloud (and search grid) any track has had, plus
  // headroom: any person may be the next to reach it (one walking up to the camera has 2-3 times
  // the points of one at the back of the room, two people the detector merged for a moment
  // more), and growing each track's buffers on its own would allocate again at every track's new
  // largest cloud.
  // Twice the size: each step reallocates every track, so steps are few (a person's cloud grows
  // 2-3 times from the back of the room to the camera).
  if (cloud.size() > reserved_) reserve_all(2 * cloud.size(), 0);
  auto it = tracks_.find(id);
  if (it == tracks_.end()) {
    if (!spare_.empty()) {
      Tracks::node_type node = std::move(spare_.back());
      spare_.pop_back();
      node.key() = id;
      node.mapped()->reset();
      it = tracks_.insert(std::move(node)).position;
    } else {
      it = tracks_.emplace(id, std::make_unique<PersonFlow>(params_)).first;
      it->second->reserve(reserved_, reserved_cells_);
    }
  }
  const FlowStats stats = it->second->compute(cloud, t);
  const size_t cells = it->second->grid_cells();
  if (cells > reserved_cells_) reserve_all(0, cells + cells / 2);
  return stats;
}

const FlowCloud* SceneFlow::flow(uint32_t id) const {
  auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : &it->second->flow();
}

const PersonFlow* SceneFlow::person(uint32_t id) const {
  auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : it->second.get();
}

void SceneFlow::forget_stale(double t) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (t - it->second->last_time() > params_.forget_after) {
      spare_.push_back(tracks_.extract(it++));
    } else {
      ++it;
    }
  }
}

}  // namespace actiond::flow
