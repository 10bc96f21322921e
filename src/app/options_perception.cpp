#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_perception_options(OptionTable& t, perception::PerceptionParams& p) {
  t.section("perception", "People detection (tracking by detection, thesis chapter 3)");
  t.section("perception.cloud", "depth + colour to a point cloud");
  t.add("roi_left", p.cloud.roi_left, 0, 4096, "region of interest: first column (pixels)");
  t.add("roi_top", p.cloud.roi_top, 0, 4096, "region of interest: first row (pixels)");
  t.add("roi_width", p.cloud.roi_width, 0, 4096, "region of interest: width in pixels (0 = whole image)");
  t.add("roi_height", p.cloud.roi_height, 0, 4096, "region of interest: height in pixels (0 = whole image)");
  t.add("min_depth", p.cloud.min_depth, 0.0, 10.0, "metres; nearer depth readings are ignored");
  t.add("max_depth", p.cloud.max_depth, 0.5, 20.0, "metres; farther depth readings are ignored");

  t.section("perception.voxel", "voxel grids (hash grid, centroid and mean colour per voxel)");
  t.add("detection_leaf", p.voxel.detection_leaf, 0.01, 0.3,
        "metres; voxel edge for ground, clustering and people (PCL people: 0.06)");
  t.add("detection_stride", p.voxel.detection_stride, 0, 8,
        "pixels; only every n-th row and column enters the detection grid (0 = auto: the largest "
        "stride that samples every voxel up to max_depth, 3 for a VGA Kinect at 8 m)");
  t.add("flow_leaf", p.voxel.flow_leaf, 0.005, 0.1,
        "metres; voxel edge of the person clouds given to the flow");

  t.section("perception.ground", "ground plane (RANSAC + least squares, kept over time)");
  t.add("camera_height", p.ground.camera_height, 0.0, 5.0,
        "metres above the floor; 0 = unknown (find the floor automatically)");
  t.add("camera_tilt_deg", p.ground.camera_tilt_deg, -90.0, 90.0,
        "degrees the optical axis points down (seed and expected up)");
  t.add("max_angle_deg", p.ground.max_angle_deg, 1.0, 89.0,
        "degrees; a floor normal farther from the expected up is refused");
  t.add("min_camera_height", p.ground.min_camera_height, 0.0, 10.0,
        "metres; a floor implying a lower camera is refused");
  t.add("max_camera_height", p.ground.max_camera_height, 0.1, 20.0,
        "metres; a floor implying a higher camera is refused");
  t.add("inlier_distance", p.ground.inlier_distance, 0.005, 0.3, "metres from the plane that count as floor");
  t.add("ransac_iterations", p.ground.ransac_iterations, 1, 10000,
        "most RANSAC hypotheses per search (the adaptive rule, 99.9 % confidence, may stop earlier)");
  t.add("min_inliers", p.ground.min_inliers, 3, 1000000, "voxels; fewer means no floor in view");
  t.add("min_inlier_fraction", p.ground.min_inlier_fraction, 0.0, 1.0,
        "fraction of the voxels that must be floor");
  t.add("reestimate_interval", p.ground.reestimate_interval, 1, 100000,
        "frames between full searches once a floor is known");
  t.add("max_step_deg", p.ground.max_step_deg, 0.0, 90.0,
        "degrees; a per-frame refinement turning the floor more is refused");
  t.add("max_step_height", p.ground.max_step_height, 0.0, 5.0,
        "metres; a per-frame refinement moving the floor more is refused");

  t.section("perception.cluster", "Euclidean clustering above the floor");
  t.add("min_height", p.cluster.min_height, 0.0, 2.0, "metres above the floor; lower voxels are floor");
  t.add("max_height", p.cluster.max_height, 0.5, 100.0,
        "metres above the floor; higher voxels (ceiling, wall tops) are not clustered");
  t.add("tolerance_leaves", p.cluster.tolerance_leaves, 1.0, 10.0, "neighbour distance in detection leaves");
  t.add("min_points", p.cluster.min_points, 1, 1000000, "voxels; smaller clusters are dropped");
  t.add("max_points", p.cluster.max_points, 1, 10000000, "voxels; larger clusters are dropped");

  t.section("perception.detector", "people among the clusters (head-based sub-clustering)");
  t.add("min_height", p.detector.min_height, 0.3, 3.0,
        "metres; lowest head of a new person (PCL people: 1.3)");
  t.add("max_height", p.detector.max_height, 0.5, 3.5, "metres; highest head (PCL people: 2.3)");
  t.add("min_height_near_track", p.detector.min_height_near_track, 0.3, 3.0,
        "metres; lowest head near a tracked person (seated, crouching)");
  t.add("track_radius", p.detector.track_radius, 0.0, 5.0, "metres on the floor; 'near a tracked person'");
  t.add("min_width", p.detector.min_width, 0.0, 5.0, "metres; smallest extent on the floor");
  t.add("max_width", p.detector.max_width, 0.1, 5.0, "metres; largest extent on the floor (arms stretched)");
  t.add("head_min_distance", p.detector.head_min_distance, 0.05, 2.0,
        "metres between two heads (PCL people: 0.3)");
  t.add("head_window", p.detector.head_window, 0.02, 1.0,
        "metres; a head is the highest point within this floor radius");
  t.add("head_drop", p.detector.head_drop, 0.0, 1.0,
        "metres; points around a head (shoulders) must be this much lower");
  t.add("person_radius", p.detector.person_radius, 0.1, 3.0,
        "metres; farther voxels do not belong to a head");
  t.add("min_vertical_coverage", p.detector.min_vertical_coverage, 0.0, 1.0,
        "fraction of 10 cm height bins a person fills");
  t.add("merge_distance", p.detector.merge_distance, 0.0, 2.0,
        "metres; a fragment this close to a person joins it");
  t.add("cut_min_band", p.detector.cut_min_band, 0.0, 5.0,
        "metres; a person cut by the image top: narrowest band of top-row voxels ...");
  t.add("cut_max_band", p.detector.cut_max_band, 0.0, 5.0, "metres; ... and widest");
  t.add("cut_min_top", p.detector.cut_min_top, 0.0, 3.0, "metres; a cut person reaches at least this high ...");
  t.add("cut_min_extent", p.detector.cut_min_extent, 0.0, 3.0, "metres; ... spans at least this much ...");
  t.add("cut_max_bottom", p.detector.cut_max_bottom, 0.0, 3.0,
        "metres; ... and starts this low (or is cut by the image bottom too)");
  t.add("min_points", p.detector.min_points, 1, 1000000, "detection voxels per person");

  t.section("perception.background", "the learned empty room of a static camera (per-pixel depth)");
  t.add("enabled", p.background.enabled,
        "only what stands in front of the learned room can be a person (docs/background.md)");
  t.add("learn_s", p.background.learn_s, 0.0, 3600.0,
        "seconds a depth must dominate a pixel (not under a person) to become its background");
  t.add("reveal_s", p.background.reveal_s, 0.0, 3600.0,
        "seconds for a farther depth to replace the background (what stood there left)");
  t.add("absorb_s", p.background.absorb_s, 0.0, 3600.0,
        "seconds for a nearer depth, not under a person, to join the background (a moved chair)");
  t.add("margin", p.background.margin, 0.0, 1.0,
        "metres; foreground is nearer than the background by more than margin + margin_z2 * z^2");
  t.add("margin_z2", p.background.margin_z2, 0.0, 0.1, "1/metre; the depth-dependent part of the margin");
  t.add("adapt", p.background.adapt, 0.0, 1.0, "weight of a frame that sees the background in its mean");
  t.add("path", p.background.path,
        "file kept across restarts (\"\" = $STATE_DIRECTORY/background.bin under systemd, else none)");
  t.add("save_interval_s", p.background.save_interval_s, 1.0, 86400.0,
        "seconds between writes of the background file (and at shutdown)");
}

}  // namespace actiond::app
