#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_flow_options(OptionTable& t, flow::FlowParams& p) {
  t.section("flow", "3D optical flow of each tracked person (thesis chapter 5)");
  t.add("reference", p.reference,
        "velocities relative to: absolute, centroid (minus the cloud centroid's velocity), median (minus the "
        "median matched velocity: a walking person's arms look like a standing person's)",
        {"absolute", "centroid", "median"});
  t.add("max_dt", p.max_dt, 0.001, 10.0, "seconds: two clouds further apart give no flow (the track restarts)");
  t.add("forget_after", p.forget_after, 0.0, 3600.0, "seconds: a track not seen this long loses its flow state");

  t.section("flow.match", "6-D nearest-neighbour correspondences: x y z and weighted colour (thesis 5.3.1)");
  t.add("matching", p.match.matching, "correspondences: one_way (k = 1, current to previous) or reciprocal (both ways, intersected)",
        {"one_way", "reciprocal"});
  t.add("color_space", p.match.color_space, "colour in the match: rgb, or hsv (as the cone s v cos h, s v sin h, v)",
        {"rgb", "hsv"});
  t.add("color_weight", p.match.color_weight, 0.0, 10.0,
        "metres per unit of colour distance (channels in [0, 1]); 0 = geometry only");
  t.add("motion_prediction", p.match.motion_prediction,
        "look current points up at p minus the cloud centroid's shift (centroid) or at p (none): follows a walking body",
        {"centroid", "none"});
  t.add("prediction_min_speed", p.match.prediction_min_speed, 0.0, 10.0,
        "m/s: predict only when the centroid moves faster (a slow centroid shift is points coming and going)");
  t.add("max_match_distance", p.match.max_match_distance, 0.001, 2.0,
        "metres (6-D distance): farther candidates are no correspondence");
  t.add("search", p.match.search,
        "nearest-neighbour search, both exact: grid (3-D cells searched in rings, faster) or kdtree (nanoflann, 6-D)",
        {"grid", "kdtree"});
  t.add("grid_cell", p.match.grid_cell, 0.005, 1.0,
        "metres: the grid search's cell (speed only, not the result; best at 2-3x the point spacing)");

  t.section("flow.rejection", "correspondence rejection (thesis 5.3.2), stages in this order");
  t.add("enabled", p.rejection.enabled, "apply the rejection stages below");
  t.add("one_to_one", p.rejection.one_to_one, "keep only the closest current point per previous point");
  t.add("max_speed", p.rejection.max_speed, 0.1, 100.0, "m/s: faster correspondences are wrong matches");
  t.add("min_speed", p.rejection.min_speed, 0.0, 10.0, "m/s: slower correspondences are sensor noise (thesis norm threshold)");
  t.add("support_radius", p.rejection.support_radius, 0.0, 1.0,
        "metres: neighbourhood of the support test (0 = off)");
  t.add("min_support", p.rejection.min_support, 0, 1000,
        "a kept vector needs this many other kept vectors within support_radius");

  t.section("flow.change", "voxel occupancy change detection as a pre-filter (thesis 5.2)");
  t.add("enabled", p.change.enabled, "match only points in voxels the previous cloud left empty (a still person gets no flow)");
  t.add("voxel_size", p.change.voxel_size, 0.001, 1.0, "metres");
}

}  // namespace actiond::app
