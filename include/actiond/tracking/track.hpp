#pragma once
// A tracked person: a stable id, a state, the filtered motion, the bounded history the global
// cues read (thesis 4.1: centroid and bounding box per frame), and the person clouds of this and
// the previous detection for the flow (thesis 5.3).
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/color_histogram.hpp"
#include "actiond/tracking/appearance.hpp"
#include "actiond/tracking/constant_velocity_filter.hpp"
#include "actiond/tracking/ring_buffer.hpp"

#include <Eigen/Geometry>

#include <cstdint>

namespace actiond::tracking {

// Tentative: new, not yet confirmed_hits detections in a row. Confirmed: detected this frame.
// Lost: confirmed once, missed now (predicted, may come back within lost_timeout). Deleted:
// reported for one update, then removed.
enum class TrackState : uint8_t { Tentative, Confirmed, Lost, Deleted };
const char* to_string(TrackState s);

struct TrackSample {
  double t = 0;                                        // seconds (the time given to update)
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // ground frame, measured
  Eigen::AlignedBox3f box;                             // ground frame
  float height = 0;                                    // top of the head, metres
};

struct Track {
  uint64_t id = 0;
  TrackState state = TrackState::Tentative;
  ConstantVelocityFilter filter;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // filtered x, y; z = last measured centroid height
  Eigen::AlignedBox3f box;                             // last measured box
  float height = 0;                                    // filtered head height
  float confidence = 0;                                // last detection's
  perception::ColorHistogram histogram;                // running appearance, whole person
  Appearance appearance;                               // running upper / lower body colours (re-identification)
  int hits = 0;                                        // detections in a row
  int total_hits = 0;
  int misses = 0;  // frames in a row without a detection
  int close_frames = 0;  // frames in a row within merge_distance of an older confirmed track
  double first_seen = 0, last_seen = 0;
  int detection = -1;  // index of this frame's detection, -1 when missed
  // Confirmed in this update with the id of a departed track (one reported deleted before):
  // the person is back, not new.
  bool returned = false;
  RingBuffer<TrackSample> history;
  // The person's points (ground frame, flow resolution) at cloud_time and at the detection
  // before (previous_cloud_time); empty until there are two.
  PointCloud cloud, previous_cloud;
  double cloud_time = 0, previous_cloud_time = 0;

  Eigen::Vector2f velocity() const { return filter.velocity().cast<float>(); }
  bool active() const { return state == TrackState::Confirmed || state == TrackState::Lost; }
};

}  // namespace actiond::tracking
