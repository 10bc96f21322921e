#include "actiond/flow/scene_flow.hpp"

namespace actiond::flow {

SceneFlow::SceneFlow(const FlowParams& params) : params_(params) {
  PersonFlow check(params_);  // unknown option names fail here, not at the first person
  (void)check;
}

FlowStats SceneFlow::compute(uint32_t id, const PointCloud& cloud, double t) {
  auto it = tracks_.find(id);
  if (it == tracks_.end()) {
    std::unique_ptr<PersonFlow> pf;
    if (!spare_.empty()) {
      pf = std::move(spare_.back());
      spare_.pop_back();
      pf->reset();
    } else {
      pf = std::make_unique<PersonFlow>(params_);
    }
    it = tracks_.emplace(id, std::move(pf)).first;
  }
  return it->second->compute(cloud, t);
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
      spare_.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace actiond::flow
