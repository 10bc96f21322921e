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
  double appearance_weight = 4.0;  // cost per unit of colour histogram distance (0..1)
  double max_appearance = 0.8;     // histogram distance above which a pair is refused
};

struct TrackingParams {
  KalmanParams kalman;
  AssociationParams association;
  int confirm_hits = 3;             // detections in a row before a tentative track is confirmed
  int tentative_max_misses = 1;     // misses that delete a tentative track
  double lost_timeout = 2.0;        // seconds a lost track is kept (and may come back) before deletion
  double min_confidence = 0.5;      // detections below start no new track
  double min_new_separation = 0.4;  // metres: no new track this close to an existing one
  int history_length = 150;         // samples kept per track (5 s at 30 fps)
};

}  // namespace actiond::tracking
