#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_tracking_options(OptionTable& t, tracking::TrackingParams& p) {
  t.section("tracking", "People tracking (Kalman filter + Hungarian association, thesis chapter 3)");
  t.add("confirm_hits", p.confirm_hits, 1, 100, "detections in a row that confirm a new track");
  t.add("tentative_max_misses", p.tentative_max_misses, 0, 100, "misses that delete a tentative track");
  t.add("kalman_restart_misses", p.kalman_restart_misses, 0, 100000,
        "a track back after more misses than this restarts its motion model");
  t.add("lost_timeout", p.lost_timeout, 0.0, 60.0, "seconds a lost track is kept and may come back");
  t.add("min_confidence", p.min_confidence, 0.0, 1.0, "detections below this start no track");
  t.add("min_new_separation", p.min_new_separation, 0.0, 5.0,
        "metres; no new track this close to an existing one");
  t.add("merge_distance", p.merge_distance, 0.0, 5.0,
        "metres; two confirmed tracks this close for merge_frames frames are one person");
  t.add("merge_frames", p.merge_frames, 1, 100000, "frames; see merge_distance (the younger track is deleted)");
  t.add("history_length", p.history_length, 1, 100000, "samples (centroid, box, time) kept per track");
  t.section("tracking.kalman", "constant-velocity Kalman filter on the floor");
  t.add("acceleration_std", p.kalman.acceleration_std, 0.01, 50.0, "m/s^2; white-noise acceleration");
  t.add("measurement_std", p.kalman.measurement_std, 0.001, 2.0, "metres; detection noise on the floor");
  t.add("initial_velocity_std", p.kalman.initial_velocity_std, 0.0, 20.0,
        "m/s; velocity uncertainty of a new track");
  t.add("height_rate_std", p.kalman.height_rate_std, 0.0, 20.0, "m/s; how fast the height may change");
  t.add("height_measurement_std", p.kalman.height_measurement_std, 0.001, 2.0, "metres; height noise");
  t.section("tracking.association", "detection to track association (global nearest neighbour)");
  t.add("gate_chi2", p.association.gate_chi2, 0.1, 1000.0, "squared Mahalanobis gate (2 dof; 13.8 = 99.9 %)");
  t.add("max_distance", p.association.max_distance, 0.05, 20.0, "metres on the floor; hard gate");
  t.add("appearance_weight", p.association.appearance_weight, 0.0, 1000.0,
        "cost per unit of colour histogram distance");
  t.add("max_appearance", p.association.max_appearance, 0.0, 1.0,
        "histogram distance above which a pair is refused (1 = never)");
  t.add("continuity_bonus", p.association.continuity_bonus, 0.0, 1000.0,
        "cost taken off the pairs of a track matched in the last frame (0 = off)");
  t.add("merged_margin", p.association.merged_margin, -1.0, 5.0,
        "metres; a missed track predicted this close to another's detection box: that track's appearance "
        "is not blended (negative = off)");
  t.add("revive_radius", p.association.revive_radius, 0.0, 10.0,
        "metres; second round: a missed track takes a detection this close to where it was last seen ...");
  t.add("revive_speed", p.association.revive_speed, 0.0, 10.0, "m/s; ... plus this much per second since then ...");
  t.add("revive_max_distance", p.association.revive_max_distance, 0.0, 20.0, "metres; ... at most this far");
  t.add("revive_max_appearance", p.association.revive_max_appearance, 0.0, 1.0,
        "histogram distance above which the second round refuses a pair");
  t.section("tracking.reid",
            "re-identification: a newly confirmed track takes the id of a lost or departed person it looks like");
  t.add("timeout", p.reid.timeout, 0.0, 86400.0,
        "seconds a person deleted after lost_timeout is remembered and may come back with the same id (0 = never)");
  t.add("max_appearance", p.reid.max_appearance, 0.0, 1.0,
        "upper/lower body colour distance (0..1) above which a candidate is refused");
  t.add("margin", p.reid.margin, 0.0, 1.0,
        "the second-best candidate must be this much farther in appearance, or the track keeps its new id");
  t.add("max_height", p.reid.max_height, 0.0, 3.0, "metres of head height difference allowed");
  t.add("radius", p.reid.radius, 0.0, 100.0, "metres from where the candidate was last seen ...");
  t.add("speed", p.reid.speed, 0.0, 20.0, "m/s; ... plus this much per second since then");
}

}  // namespace actiond::app
