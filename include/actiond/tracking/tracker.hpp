#pragma once
// Multi-person tracker on the floor (the tracking phase of thesis 3.1): predicts every track,
// associates this frame's detections by global nearest neighbour (Hungarian algorithm on a cost
// of Mahalanobis distance plus colour histogram distance, with a Mahalanobis gate), updates the
// matched tracks, starts tentative tracks from unmatched detections and retires tracks that are
// lost too long. Ids are stable and never given to anyone else; a track confirmed now takes the
// id of a lost or departed one it re-identifies (ReidParams).
#include "actiond/perception/detection.hpp"
#include "actiond/tracking/hungarian.hpp"
#include "actiond/tracking/params.hpp"
#include "actiond/tracking/track.hpp"

#include <span>
#include <vector>

namespace actiond::tracking {

class Tracker {
 public:
  explicit Tracker(const TrackingParams& params = {});

  // Once per frame, with the frame time in seconds (monotonic; an older time is treated as
  // no time passing). Returns all tracks, including those deleted in this update.
  const std::vector<Track>& update(const std::vector<perception::Detection>& detections, double t);
  const std::vector<Track>& tracks() const { return tracks_; }
  // Floor positions of the confirmed and lost tracks: the PeopleDetector's hints for seated people.
  std::span<const Eigen::Vector2f> hints() const { return hints_; }
  // The track matched to detection d in the last update, or -1.
  int track_of_detection(size_t d) const { return d < det_track_.size() ? det_track_[d] : -1; }
  void reset();
  // Departed people still remembered (ReidParams::timeout).
  size_t departed() const { return departed_.size(); }

 private:
  // A confirmed track deleted after lost_timeout, kept for re-identification.
  struct Departed {
    uint64_t id = 0;
    double last_seen = 0;
    Eigen::Vector2f position = Eigen::Vector2f::Zero();  // where it was last seen
    Appearance appearance;
    perception::ColorHistogram histogram;
  };
  void reidentify(double t);
  bool remember(const Track& tr);
  void drop_absorbed();
  void revive(const std::vector<perception::Detection>& detections, double t, std::vector<int>& match);
  void merge_duplicates();
  void retire_deleted();
  void mark_merged(const std::vector<perception::Detection>& detections, const std::vector<int>& match);
  void start_track(const perception::Detection& d, int j, double t);

  TrackingParams params_;
  std::vector<Track> tracks_;
  std::vector<Track> spare_;  // retired tracks: their buffers serve the next new tracks
  std::vector<Eigen::Vector2f> hints_;
  std::vector<int> det_track_;
  // Work space of update() and revive(), kept so that a steady frame allocates nothing.
  AssignmentSolver solver_;
  std::vector<double> cost_, revive_cost_;
  std::vector<int> match_, revive_match_, revive_rows_, revive_cols_;
  std::vector<char> taken_;
  std::vector<char> merged_;  // per detection of this update: holds a missed partner (mark_merged)
  std::vector<Appearance> det_appearance_;  // per detection of this update
  std::vector<int> confirmed_now_;          // tracks confirmed in this update (reidentify)
  std::vector<char> absorbed_;              // per track: a lost one whose id went to a new track
  std::vector<Departed> departed_;          // fixed capacity (kDeparted), oldest overwritten
  size_t largest_cloud_ = 0;  // points of the largest person cloud so far (buffer headroom)
  uint64_t next_id_ = 1;
  double last_t_ = 0;
  bool started_ = false;
};

}  // namespace actiond::tracking
