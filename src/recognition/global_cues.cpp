#include "actiond/recognition/global_cues.hpp"

#include <algorithm>

namespace actiond::recognition {

void GlobalCues::reset() {
  history_.clear(), first_ = 0;
  velocity_.setZero();
  has_velocity_ = false, lowered_ = false;
  standing_height_ = 0;
  label_.clear(), raw_.clear(), candidate_.clear();
}

const std::string& GlobalCues::update(double t, const Eigen::Vector3f& centroid, const Eigen::Vector3f& box) {
  if (history_.capacity() == 0) reserve();
  if (first_ > 0 && history_.size() == history_.capacity())
    history_.erase(history_.begin(), history_.begin() + ptrdiff_t(first_)), first_ = 0;
  history_.push_back({t, centroid});
  standing_height_ = std::max(standing_height_, box.z());
  lowered_ = box.z() < params_.sit_height_fraction * standing_height_;

  // Backward search (thesis 4.1.1).
  has_velocity_ = false;
  const bool by_frames = params_.velocity_search == VelocitySearch::frames;
  if (by_frames) {
    const size_t back = size_t(std::max(1, params_.back_frames));
    while (stored() > back + 1) ++first_;
    if (stored() == back + 1) {
      const Observation& o = stored(0);
      if (t > o.t) velocity_ = (centroid - o.centroid) / float(t - o.t), has_velocity_ = true;
    }
  } else {
    // Keep exactly one observation at least back_seconds old (the one the search returns).
    while (stored() > 2 && stored(1).t <= t - params_.back_seconds) ++first_;
    const Observation& o = stored(0);
    if (o.t <= t - params_.back_seconds && t > o.t)
      velocity_ = (centroid - o.centroid) / float(t - o.t), has_velocity_ = true;
  }
  if (!has_velocity_) return label_;

  // Rules (thesis 4.2) with per-second thresholds.
  const float vz = velocity_.z(), kmh = speed_kmh();
  // Seated (thesis: "sitting down", box proportions), with two physical limits the plain rule
  // lacks: nobody seated moves across the floor (a runner's wide stride gave a seated aspect),
  // and the aspect only decides while the track has never been seen standing (a standing person
  // with an arm out is wide, not seated; once the standing height is known, the height decides).
  const float wide = std::max(box.x(), box.y());
  const bool seen_standing = standing_height_ >= params_.known_standing_m;
  const bool low = box.z() < params_.sit_height_fraction * standing_height_ ||
                   (!seen_standing && wide > 0 && box.z() / wide < params_.sit_aspect);
  const bool seated = low && kmh < params_.sit_max_kmh;
  if (vz > params_.vertical_rate)
    raw_ = "standing_up";
  else if (seated)
    raw_ = "sitting";
  else if (vz < -params_.vertical_rate)
    raw_ = "crouching";
  else if (kmh < params_.standing_max_kmh)
    raw_ = "standing";
  else if (kmh < params_.walking_max_kmh)
    raw_ = "walking";
  else if (kmh < params_.jogging_max_kmh)
    raw_ = "jogging";
  else
    raw_ = "running";

  // Hysteresis in time.
  if (raw_ != candidate_) candidate_ = raw_, candidate_since_ = t;
  if (candidate_ != label_ && (label_.empty() || t - candidate_since_ >= params_.hold_s - 1e-9)) label_ = candidate_;
  return label_;
}

}  // namespace actiond::recognition
