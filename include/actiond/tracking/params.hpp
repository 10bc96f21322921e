#pragma once
// Parameters of the tracking module, loaded from the [tracking] section of the config file
// (bound in src/app/options_tracking.cpp; defaults here are the shipped defaults).

namespace actiond::tracking {

// A constant-velocity Kalman filter per track on the floor (x, y, vx, vy), height separately.
struct KalmanParams {
  double acceleration_std = 2.0;         // m/s^2, white-noise acceleration (people start and stop)
  double measurement_std = 0.08;         // metres, detection centroid noise on the floor
  double initial_velocity_std = 1.5;     // m/s, a new track may already walk
  double height_rate_std = 1.0;          // m/s, how fast the height may change (sitting down)
  double height_measurement_std = 0.05;  // metres
};

// Association of detections to tracks (global nearest neighbour, Hungarian algorithm).
struct AssociationParams {
  double gate_chi2 = 13.8;         // Mahalanobis gate, 2 dof (99.9 %)
  double max_distance = 1.2;       // metres on the floor, a hard gate whatever the covariance
  // Cost per unit of colour histogram distance (0..1). When two people pass close, their
  // Mahalanobis distances are alike and the colours must decide: at 4 the tracks followed the
  // wrong person (6-person synthetic scene seed 1: 23 id switches in 30 s, 14 at 15).
  double appearance_weight = 15.0;
  double max_appearance = 0.8;     // histogram distance above which a pair is refused
  // Cost taken off the pairs of a track that was matched in the last frame (0 = off): two tracks
  // near one person (or one merged detection of two) otherwise take turns frame by frame. At 4
  // the six synthetic scenes lost 9 of 64 id switches (3-person seed 1: 16 -> 8), none gained.
  double continuity_bonus = 4.0;
  // A detection is "merged" when an unmatched active track is predicted within this margin
  // (metres) of its floor box: its track's appearance is then not blended (negative = off).
  // With continuity_bonus 4: six scenes 55 -> 49 id switches (6p seed 1 19 -> 13), none gained.
  double merged_margin = 0.1;
  // Second round for the detections and tracks the first left unmatched: a track missed for a
  // while (its person hidden, or detected in pieces) is given back a detection within
  // revive_radius + revive_speed x (time since it was seen) of where it was last seen, and
  // of similar colours, rather than starting a new track (a new id) for its person.
  double revive_radius = 0.5;           // metres
  double revive_speed = 1.5;            // m/s, how far a hidden person may have walked
  double revive_max_distance = 2.5;     // metres, at most
  double revive_max_appearance = 0.5;   // histogram distance
};

// Re-identification (tracking/appearance.hpp): a track confirmed now may be a person lost
// before, either still in the lost state but beyond the second round's reach (hidden, then seen
// elsewhere) or departed (deleted after lost_timeout: left the view, or hidden long) within
// `timeout` seconds. The candidate nearest in appearance (upper and lower body colours) within
// the gates gives it its id back, when no other candidate comes within `margin` of it.
struct ReidParams {
  double timeout = 120.0;         // seconds a departed person is remembered (0 = never)
  double max_appearance = 0.35;   // upper/lower body distance (0..1) above which a pair is refused
  double margin = 0.05;           // the second-best candidate must be this much farther (ambiguous: a new id)
  double max_height = 0.15;       // metres of head height difference
  double radius = 1.0;            // metres; the floor distance allowed from where the person was last seen ...
  double speed = 2.0;             // m/s; ... plus this much per second since (a brisk walk)
};

struct TrackingParams {
  KalmanParams kalman;
  AssociationParams association;
  ReidParams reid;
  int confirm_hits = 3;             // detections in a row before a tentative track is confirmed
  int tentative_max_misses = 1;     // misses that delete a tentative track
  int kalman_restart_misses = 10;   // a track back after more misses restarts its motion model
  double lost_timeout = 2.0;        // seconds a lost track is kept (and may come back) before deletion
  double min_confidence = 0.5;      // detections below start no new track
  double min_new_separation = 0.4;  // metres: no new track this close to an existing one
  // Two confirmed tracks closer than this (floor) for merge_frames frames in a row follow one
  // person (detected twice for a moment): the younger one is deleted.
  double merge_distance = 0.25;
  int merge_frames = 10;
  int history_length = 150;         // samples kept per track (5 s at 30 fps)
};

}  // namespace actiond::tracking
