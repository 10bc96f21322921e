#pragma once
// The optical flow calculator (thesis 5.3.2): velocity per correspondence, and the annotated cloud.
#include "actiond/flow/correspondence.hpp"
#include "actiond/flow/flow_cloud.hpp"

#include <vector>

namespace actiond::flow {

// v = (p_cur - p_prev) / dt for every correspondence.
void compute_velocities(const PointCloud& prev, const PointCloud& cur, float dt, std::vector<Correspondence>& corr);

// Writes the kept correspondences into `out` (whose points are the current cloud and whose other
// fields are reset here): velocity, norm, defined, and the previous velocity = the velocity the
// matched previous point had in `prev_flow` (0 where it had none).
void annotate(const std::vector<Correspondence>& corr, const FlowCloud* prev_flow, float dt, FlowCloud& out);

}  // namespace actiond::flow
