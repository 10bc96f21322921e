#pragma once
// Parameters of the perception module, loaded from the [perception] section of the config file
// (bound in src/app/options_perception.cpp; defaults here are the shipped defaults).
// Our own tracking-by-detection front end (thesis chapter 3 stands on the PCL people module of
// Munaro et al.; the defaults follow it where it has one: 6 cm voxels, 1.3-2.3 m people, heads
// at least 0.3 m apart).

#include <string>

namespace actiond::perception {

// Depth + colour to an organised cloud (CloudBuilder).
struct CloudParams {
  int stride = 1;  // build every stride-th row and column only (1 = every pixel)
  // Region of interest in pixels; width or height 0 = the whole image.
  int roi_left = 0, roi_top = 0, roi_width = 0, roi_height = 0;
  double min_depth = 0.3;  // metres; nearer readings are set invalid (sensor minimum)
  double max_depth = 8.0;  // metres; farther readings are set invalid (too noisy to use)
};

// Hash-grid downsampling (VoxelFilter).
struct VoxelParams {
  double detection_leaf = 0.06;  // voxel edge for ground, clustering and people (PCL people: 6 cm)
  // Only every detection_stride-th row and column enters the detection grid. Person points at
  // flow resolution are recovered at full resolution (every pixel of the strided blocks).
  // 0 = auto (detection_stride() in perception_stage.hpp): the largest stride whose samples at
  // the far depth limit are still less than a voxel apart, so that no voxel in range is skipped
  // (3 for a VGA Kinect at 8 m). Six synthetic scenes, auto against 2: MOTA higher on 5 of 6,
  // recall within -0.002..+0.002, id switches 45 against 49, the voxel stage about half the time.
  int detection_stride = 0;
  double flow_leaf = 0.02;  // voxel edge of the person clouds handed to the flow (thesis 5.3)
};

// Ground plane (GroundPlane): RANSAC + least squares, kept over time.
struct GroundParams {
  // Seed from the mounting: camera height above the floor (0 = unknown: search automatically)
  // and downward tilt of the optical axis. A seeded plane is also used when none is found.
  double camera_height = 0.0;
  double camera_tilt_deg = 0.0;
  double max_angle_deg = 45.0;  // plane normal at most this far from the expected up
  double min_camera_height = 0.3, max_camera_height = 4.0;  // plausible camera heights, metres
  double inlier_distance = 0.04;                            // metres from the plane
  int ransac_iterations = 120;  // at most; the adaptive stopping rule (99.9 %) may stop earlier
  int min_inliers = 150;  // voxels; fewer = no floor in view
  double min_inlier_fraction =
      0.15;                      // of the voxels offered (an oblique plane cutting a strip of floor has less)
  int reestimate_interval = 30;  // frames between full RANSAC searches once a plane is known
  double max_step_deg = 5.0;     // a per-frame refinement that turns the plane more is refused
  double max_step_height = 0.10;  // ... or moves it more (metres)
};

// Euclidean clustering of the voxels above the floor (Clusterer).
struct ClusterParams {
  double min_height = 0.1;        // metres above the floor; lower voxels are floor
  double max_height = 3.0;        // metres; higher voxels (ceiling, wall tops) are nobody's
  double tolerance_leaves = 2.0;  // neighbour distance in detection leaves (2 x 6 cm)
  int min_points = 20;            // voxels
  int max_points = 6000;          // voxels
};

// People among the clusters (PeopleDetector).
struct DetectorParams {
  double min_height = 1.3, max_height = 2.3;  // metres (top of the head above the floor)
  // A cluster within track_radius (floor distance) of an existing track (the caller passes the
  // confirmed tracks' positions) may be as low as this: a seated or crouching person.
  double min_height_near_track = 1.0;
  double track_radius = 0.6;
  double min_width = 0.1, max_width = 1.6;  // metres, extent on the floor (arms may be stretched)
  double head_min_distance = 0.3;           // metres between two heads (local height maxima)
  double head_window = 0.15;                // a head is the highest point within this floor radius
  // ... and half of the cells around it (up to 2 x head_window) are at least this much
  // lower (shoulders): the flat top of a wall or a cupboard has no heads.
  double head_drop = 0.12;
  double person_radius = 0.9;  // voxels farther than this from every head are not the person's
  // A person covers at least this fraction of the 10 cm height bins from the floor to the head
  // (an arm or a table top does not).
  double min_vertical_coverage = 0.4;
  double merge_distance = 0.25;  // a fragment this close (floor gap) to a person joins it
  // A person cut by the top of the image (head above the view): the voxels seen in the top rows
  // form a band cut_min_band..cut_max_band wide (shoulders, arms); the visible part reaches at
  // least cut_min_top, spans cut_min_extent, and starts at most cut_max_bottom above the floor
  // (or is cut by the bottom of the image too).
  double cut_min_band = 0.15, cut_max_band = 0.8;  // metres
  double cut_min_top = 1.0;                         // metres
  double cut_min_extent = 0.8;                      // metres
  double cut_max_bottom = 0.3;                      // metres
  int min_points = 20;           // detection voxels per person
};

// The learned empty room of a static camera (BackgroundModel).
struct BackgroundParams {
  // On by default since the room behind a person who leaves is learned at once only where it
  // continues the room beside it (a person standing behind was learned before: recall 0.923 ->
  // 0.753 on selection scene 801). Selection scenes 801-805, off -> on: MOTA up on all five,
  // detection precision 0.982-0.997 -> 0.986-0.997 (docs/background.md).
  bool enabled = true;
  double learn_s = 1.0;    // seconds a depth must dominate where no background is known yet
  double reveal_s = 1.0;   // ... where it is farther than the background (what stood there left)
  double absorb_s = 60.0;  // ... where it is nearer (a chair moved and left there)
  // Foreground = in front of the background by more than margin + margin_z2 * z^2 (metres): the
  // depth step of a Kinect's 1/8 pixel disparity is 0.0032 z^2, its noise about 0.0016 z^2.
  double margin = 0.03;
  double margin_z2 = 0.008;
  double adapt = 0.02;  // weight of a frame that sees the background in its running mean
  // The file the app keeps the background in across restarts ("" = $STATE_DIRECTORY/background.bin
  // when the service manager sets a state directory, else none) and how often it is written.
  std::string path;
  double save_interval_s = 300.0;
};

struct PerceptionParams {
  CloudParams cloud;
  VoxelParams voxel;
  GroundParams ground;
  ClusterParams cluster;
  DetectorParams detector;
  BackgroundParams background;
};

}  // namespace actiond::perception
