#include "actiond/flow/person_flow.hpp"

#include "actiond/core/error.hpp"
#include "actiond/flow/flow_calculator.hpp"
#include "actiond/core/headroom.hpp"

#include <algorithm>

namespace actiond::flow {

FlowReference parse_flow_reference(const std::string& name) {
  if (name == "absolute") return FlowReference::Absolute;
  if (name == "centroid") return FlowReference::Centroid;
  if (name == "median") return FlowReference::Median;
  throw InputError("flow.reference: expected \"absolute\", \"centroid\" or \"median\", got \"" + name + "\"");
}

PersonFlow::PersonFlow(const FlowParams& params)
    : params_(params),
      mode_(parse_match_mode(params.match.matching)),
      space_(parse_color_space(params.match.color_space)),
      reference_(parse_flow_reference(params.reference)) {
  if (params.match.motion_prediction != "centroid" && params.match.motion_prediction != "none")
    throw InputError("flow.match.motion_prediction: expected \"centroid\" or \"none\", got \"" +
                     params.match.motion_prediction + "\"");
  predict_ = params.match.motion_prediction == "centroid";
  if (params.match.search != "grid" && params.match.search != "kdtree")
    throw InputError("flow.match.search: expected \"grid\" or \"kdtree\", got \"" + params.match.search + "\"");
  grid_ = params.match.search == "grid";
  if (!(params.match.grid_cell > 0))
    throw InputError("flow.match.grid_cell: expected a positive cell size in metres");
  for (auto& g : grids_) g.set_cell(float(params.match.grid_cell));
}

namespace {
Eigen::Vector3d centroid(const PointCloud& c) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (size_t i = 0; i < c.size(); ++i)
    if (c.valid(i)) s += c.point(i).cast<double>(), ++n;
  return n ? Eigen::Vector3d(s / double(n)) : s;
}
}  // namespace

void PersonFlow::reserve(size_t points, size_t cells) {
  for (auto& f : flows_) f.reserve(points);
  if (grid_)
    for (auto& g : grids_) g.reserve(points, cells);
  if (params_.change.enabled)
    for (auto& o : occupancy_) o.reserve(points);
  corr_.reserve(points), changed_.reserve(points), scratch_.reserve(points);
  match_scratch_.back.reserve(points), match_scratch_.match.reserve(points), match_scratch_.dist2.reserve(points);
  rejector_.reserve(points);
}

FlowStats PersonFlow::compute(const PointCloud& cloud, double t) {
  FlowStats stats;
  const int prev = cur_;
  cur_ = 1 - cur_;
  FlowCloud& out = flows_[cur_];
  // Copy the cloud in (the caller's buffer is reused by the next frame; this one becomes the
  // previous cloud). Vector assignment keeps our capacity, which grows with headroom.
  if (out.points.x.capacity() < cloud.size()) out.points.reserve(cloud.size() + cloud.size() / 2);
  out.points.x = cloud.x, out.points.y = cloud.y, out.points.z = cloud.z;
  out.points.r = cloud.r, out.points.g = cloud.g, out.points.b = cloud.b;
  out.points.width = int(cloud.size()), out.points.height = 1;
  stats.points = cloud.size();

  // Only the selected index is built; the other stays empty.
  if (grid_)
    grids_[cur_].build(out.points, space_, float(params_.match.color_weight));
  else
    trees_[cur_].build(out.points, space_, float(params_.match.color_weight));
  if (params_.change.enabled)
    occupancy_[cur_].build(out.points.x.data(), out.points.y.data(), out.points.z.data(), out.points.size(),
                           float(params_.change.voxel_size));

  const double dt = t - t_prev_;
  corr_.clear();
  stats.has_previous = has_prev_ && dt > 0 && dt <= params_.max_dt;
  if (stats.has_previous) {
    stats.dt = dt;
    const PointCloud& prev_cloud = flows_[prev].points;
    const uint8_t* mask = nullptr;
    if (params_.change.enabled) {
      stats.queried = detect_changes(occupancy_[prev], out.points, changed_);
      mask = changed_.data();
    } else {
      stats.queried = out.points.size();
    }
    const Eigen::Vector3d c_prev = centroid(prev_cloud), c_cur = centroid(out.points);
    float shift[3] = {0, 0, 0};
    if (predict_) {
      const Eigen::Vector3d d = c_cur - c_prev;
      // A centroid shift beyond the match radius is a segmentation jump, not motion; a slow one
      // is as likely points coming and going as the body moving.
      if (d.norm() < params_.match.max_match_distance && d.norm() > params_.match.prediction_min_speed * dt)
        for (int a = 0; a < 3; ++a) shift[a] = float(d[a]);
    }
    const float max_dist = float(params_.match.max_match_distance);
    if (grid_)
      estimate_correspondences(grids_[prev], grids_[cur_], mode_, max_dist, mask, match_scratch_, corr_, predict_ ? shift : nullptr);
    else
      estimate_correspondences(trees_[prev], trees_[cur_], mode_, max_dist, mask, match_scratch_, corr_, predict_ ? shift : nullptr);
    stats.matched = corr_.size();
    compute_velocities(prev_cloud, out.points, float(dt), corr_);
    rejector_.reject_absolute(params_.rejection, corr_, stats);

    Eigen::Vector3d ref = Eigen::Vector3d::Zero();
    if (reference_ == FlowReference::Centroid) {
      ref = (c_cur - c_prev) / dt;
    } else if (reference_ == FlowReference::Median && !corr_.empty()) {
      for (int axis = 0; axis < 3; ++axis) {
        reserve_headroom(scratch_, corr_.size());
        scratch_.resize(corr_.size());
        for (size_t k = 0; k < corr_.size(); ++k)
          scratch_[k] = axis == 0 ? corr_[k].vx : axis == 1 ? corr_[k].vy : corr_[k].vz;
        auto mid = scratch_.begin() + long(scratch_.size() / 2);
        std::nth_element(scratch_.begin(), mid, scratch_.end());
        ref[axis] = *mid;
      }
    }
    if (reference_ != FlowReference::Absolute) {
      for (auto& c : corr_) c.vx -= float(ref.x()), c.vy -= float(ref.y()), c.vz -= float(ref.z());
      for (int a = 0; a < 3; ++a) stats.reference_velocity[a] = float(ref[a]);
    }
    rejector_.reject_relative(params_.rejection, out.points, corr_, stats);
  }
  annotate(corr_, stats.has_previous ? &flows_[prev] : nullptr, float(stats.has_previous ? dt : 0.0), out);
  has_prev_ = true;
  t_prev_ = t;
  return stats;
}

}  // namespace actiond::flow
