#pragma once
// A person's appearance for re-identification: colour histograms of the upper body (the shirt)
// and of the lower body (the trousers), and the head height. One histogram of the whole person
// mixes the two garments, so two people in a blue shirt / black trousers and a black shirt /
// blue trousers look alike; split at the hips, they do not. The head is left out: skin and hair
// say little about who it is.
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/color_histogram.hpp"

namespace actiond::tracking {

struct Appearance {
  perception::ColorHistogram upper, lower;
  float height = 0;  // head height, metres (0 = unknown)

  bool empty() const { return upper.empty() && lower.empty(); }
  // Moves towards `other` by `rate` (the height too).
  void blend(const Appearance& other, float rate);
};

// From a person's points in the ground frame (z up, metres above the floor) and head height:
// lower body 0.1-0.5 of the height, upper body 0.5-0.82 (shoulders down to the hips).
void describe_appearance(const PointCloud& ground_points, float height, Appearance& out);

// The mean of the upper and lower Bhattacharyya distances (0..1) over the parts both have (legs
// hidden behind a table leave the shirt), 1 when they share none. The height is not in it:
// gates on it are the caller's.
float appearance_distance(const Appearance& a, const Appearance& b);

}  // namespace actiond::tracking
