#pragma once
// The global-cues recogniser of thesis chapter 4, for one track: rules on the centroid's
// velocity and the bounding box, with thresholds per second so they do not depend on the frame
// rate (the flaw the thesis reports in 4.3).
//
// Velocity (thesis 4.1.1): backward search, either `back_frames` frames or `back_seconds`
// seconds back (the newest stored observation at least that old); none until the history is
// long enough. Rules (thesis 4.2), in this order:
//   rising faster than vertical_rate                    -> standing_up
//   seated (box height < sit_height_fraction x the track's standing height, or, while the
//           track has not been seen standing (tallest box < known_standing_m),
//           height / max(width, depth) < sit_aspect; and horizontal speed < sit_max_kmh)
//                                                       -> sitting  (the thesis's "sitting down")
//   lowering faster than vertical_rate                  -> crouching
//   horizontal speed < standing_max_kmh                 -> standing
//                    < walking_max_kmh                  -> walking
//                    < jogging_max_kmh                  -> jogging
//                    otherwise                          -> running
// The standing height is the tallest box seen on the track. Hysteresis: a new rule result must
// hold for hold_s seconds before it becomes the reported label, so a label does not flicker.
// Inputs are plain values (time, centroid in the ground frame, box w/d/h), not tracker types.
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace actiond::recognition {

class GlobalCues {
 public:
  explicit GlobalCues(const GlobalCuesParams& params) : params_(params) {}

  // Returns the reported (held) label; "" until the velocity is known.
  const std::string& update(double t, const Eigen::Vector3f& centroid, const Eigen::Vector3f& box);
  const std::string& label() const { return label_; }
  const std::string& rule_label() const { return raw_; }  // this frame's rule result, before hysteresis
  bool has_velocity() const { return has_velocity_; }
  // This frame's box is lower than sit_height_fraction x the track's standing height (the seated
  // rule without its aspect half, which a person with an arm stretched out also meets).
  bool lowered() const { return lowered_; }
  const Eigen::Vector3f& velocity() const { return velocity_; }  // m/s, ground frame
  float speed_kmh() const { return velocity_.head<2>().norm() * 3.6f; }
  void reset();
  // Room for the observations update() keeps, so that a new track's first frames allocate nothing.
  void reserve() { history_.reserve(kHistoryRoom); }

  static bool is_locomotion(const std::string& label) {
    return label == "walking" || label == "jogging" || label == "running";
  }

 private:
  // 2 s at 30 frames/s (velocity_search "seconds" keeps back_seconds = 0.5 s of frames, "frames"
  // back_frames + 1 = 11), so a track's history does not double over its first frames.
  static constexpr size_t kHistoryRoom = 64;
  struct Observation {
    double t;
    Eigen::Vector3f centroid;
  };
  size_t stored() const { return history_.size() - first_; }
  const Observation& stored(size_t k) const { return history_[first_ + k]; }  // 0 = the oldest

  GlobalCuesParams params_;
  // The stored observations are history_[first_ ..]; the older ones are dropped in bulk just
  // before the vector would grow, so that the history keeps its storage (a deque allocates a
  // block every few frames; issue #9: no allocation per frame).
  std::vector<Observation> history_;
  size_t first_ = 0;
  Eigen::Vector3f velocity_ = Eigen::Vector3f::Zero();
  bool has_velocity_ = false, lowered_ = false;
  float standing_height_ = 0;
  std::string label_, raw_, candidate_;
  double candidate_since_ = 0;
};

}  // namespace actiond::recognition
