#pragma once
// Parameters of the flow module, loaded from the [flow] section of the config file
// (bound in src/app/options_flow.cpp; defaults here are the shipped defaults, chosen from the
// actiond-eval flow figures in the README's flow section).
#include <string>

namespace actiond::flow {

// The 6-D nearest-neighbour match of thesis 5.3.1.
struct MatchParams {
  // "reciprocal" (thesis choice: both directions, intersected) or "one_way" (current -> previous).
  std::string matching = "reciprocal";
  // "rgb" or "hsv" (thesis 5.3.1). HSV is embedded as the colour cone (s v cos h, s v sin h, v), so
  // that hue wraps around and is ignored where the colour is grey or dark (we differ on purpose
  // from a plain (h, s, v) triple, whose hue jumps from 1 to 0 and is noise on grey pixels).
  std::string color_space = "rgb";
  // Metres per unit of colour distance (colour channels in [0, 1]): 0 = geometry only.
  double color_weight = 0.3;
  // The nearest-neighbour search, both exact (the same correspondences up to ties): "grid"
  // (ColorPointGrid: a dense 3-D grid of grid_cell cells searched in rings; 0.76 ms against
  // 1.22 ms (kdtree) at 2,000 points, no allocation per frame; README flow section)
  // or "kdtree" (ColorPointTree: nanoflann over the 6-D points).
  std::string search = "grid";
  // Metres: the grid's cell, best at 2-3 times the clouds' point spacing (perception's voxel
  // leaf; 6 cm measured best for 2-2.5 cm spacing, 3-4 cm need more rings). Only
  // speed depends on it, not the result.
  double grid_cell = 0.06;
  // Correspondences farther apart (6-D distance, metres) are dropped by the matcher.
  double max_match_distance = 0.15;
  // Predict the body's displacement before matching: "centroid" looks current points up at
  // p - (centroid shift), "none" at p. A nearest neighbour cannot follow a body that slides
  // along its own surface by more than the point spacing (a walking person at 1 m/s moves 3 cm
  // per frame at 30 Hz); we differ from the thesis here on purpose (measured in the README).
  std::string motion_prediction = "centroid";
  // ... only when the centroid moves faster than this (m/s): a centroid also shifts when points
  // appear or vanish (an arm raised, an edge lost), and a wrong shift breaks still surfaces
  // (pcd-desk: 0.014 -> 0.08 m/s median false speed with an unconditional 1-2 cm shift).
  double prediction_min_speed = 0.3;
};

// Correspondence rejection (thesis 5.3.2), applied in this order; each stage is counted.
struct RejectionParams {
  bool enabled = true;
  bool one_to_one = false;  // keep only the closest of several current points matched to one previous point
  double max_speed = 5.0;   // m/s: faster than a human hand is a wrong match
  // Thesis "simple thresholding": a correspondence slower than this is noise (sensor jitter,
  // voxel centroid jitter) and is dropped. 0 keeps every slow correspondence.
  double min_speed = 0.1;
  // Thesis "complex thresholding": a surviving correspondence needs at least `min_support` other
  // surviving correspondences within `support_radius` (3-D, current cloud). 0 disables it.
  double support_radius = 0.06;
  int min_support = 4;
};

// Voxel occupancy change detection (thesis 5.2): only current points in voxels that were empty
// in the previous cloud are matched. Off by default, as in the thesis (a still person gets no flow).
struct ChangeDetectionParams {
  bool enabled = false;
  double voxel_size = 0.02;  // metres
};

struct FlowParams {
  MatchParams match;
  RejectionParams rejection;
  ChangeDetectionParams change;
  // "absolute" (camera/ground frame), "centroid" (minus the cloud centroid's velocity) or
  // "median" (minus the per-axis median of the matched velocities, robust to arm motion):
  // makes a walking person's arm motion comparable to a standing person's.
  std::string reference = "absolute";
  // A pair of clouds further apart than this (or not after each other) gives no flow.
  double max_dt = 0.5;
  // SceneFlow forgets a track not seen for this long.
  double forget_after = 2.0;
};

}  // namespace actiond::flow
