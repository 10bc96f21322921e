#include "actiond/flow/flow_calculator.hpp"

#include "actiond/core/headroom.hpp"

#include <cmath>

namespace actiond::flow {

void compute_velocities(const PointCloud& prev, const PointCloud& cur, float dt, std::vector<Correspondence>& corr) {
  const float inv = 1.f / dt;
  for (auto& c : corr) {
    c.vx = (cur.x[c.cur] - prev.x[c.prev]) * inv;
    c.vy = (cur.y[c.cur] - prev.y[c.prev]) * inv;
    c.vz = (cur.z[c.cur] - prev.z[c.prev]) * inv;
  }
}

void annotate(const std::vector<Correspondence>& corr, const FlowCloud* prev_flow, float dt, FlowCloud& out) {
  const size_t n = out.points.size();
  for (auto* v : {&out.vx, &out.vy, &out.vz, &out.pvx, &out.pvy, &out.pvz, &out.norm})
    reserve_headroom(*v, n), v->assign(n, 0.f);
  reserve_headroom(out.defined, n);
  out.defined.assign(n, 0);
  out.dt = dt;
  for (const auto& c : corr) {
    out.vx[c.cur] = c.vx, out.vy[c.cur] = c.vy, out.vz[c.cur] = c.vz;
    out.norm[c.cur] = c.speed();
    out.defined[c.cur] = 1;
    if (prev_flow && c.prev < prev_flow->size() && prev_flow->defined[c.prev]) {
      out.pvx[c.cur] = prev_flow->vx[c.prev], out.pvy[c.cur] = prev_flow->vy[c.prev],
      out.pvz[c.cur] = prev_flow->vz[c.prev];
    }
  }
}

}  // namespace actiond::flow
