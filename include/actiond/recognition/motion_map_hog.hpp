#pragma once
// Window pooling "hog" (WindowParams::pooling) of per-frame depth-motion terms (features = "dmm",
// motion_maps.hpp): the DMM-HOG of Yang, Zhang and Tian 2012 on the rolling window.
//
// The frames of the window are summed per map (front, side, top; with occupancy also the three
// occupancy maps): the sum of |map_t - map_t-1| is the window's depth motion map. Like the
// paper, each view is cropped to the bounding box of its motion over the whole window (hog_crop =
// "motion"; "box" keeps the metric box), so that the person's size and position in the box do not
// matter, and the crop is cut into hog_cells x hog_cells cells: a fixed number of cells whatever
// the crop's size is the paper's "resize each DMM to a fixed size". Per cell a histogram of
// unsigned gradient orientations (hog_bins bins, votes weighted by the gradient magnitude and
// split linearly between the two nearest bins); hog_bins = 0 keeps the cells' mean value
// instead (a resized DMM, as Chen, Liu and Kehtarnavaz 2013 feed to their classifier). Each map's
// histograms are scaled to unit length, so that a fast and a slow performer of an action give the
// same shape, then square-rooted (power normalisation: weak edges count beside strong ones). With pyramid_levels > 1 the window's halves (quarters, ...) are summed and described
// the same way (with the whole window's crop), which adds the order of the motion. The parts hold
// equal numbers of frames, or (pyramid_split = "energy") equal shares of the window's motion (the
// adaptive temporal pyramid of Yang and Tian 2014, "Super normal vector"): a person who waits
// before the action or does it faster still has its first half in the first part.
//
// With hog_profile the vector ends with the window's motion profile, what the unit-length
// histograms leave out: per part, each view's share of the part's motion (front, side, top: motion
// along the depth axis shows in the side and top maps, sideways motion in the front and top ones)
// and the part's share of the window's frames (with the energy split, the pace of the action).
// blocks() names the vector's blocks (a map of a part, then the profile) for a classifier that
// compares them one by one (kelm_kernel = "blocks").
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

#include <utility>
#include <vector>

namespace actiond::recognition {

// A gradient's vote at orientation bin position `pos` in [-0.5, bins - 0.5] (bin b's centre at b):
// (1 - t) to bin b0 and t to bin b1 = b0 + 1, around the circle of unsigned orientations. The
// floor is taken without libm's floor (the portable build has no rounding instruction) and
// without int(pos + 1) - 1, whose sum rounds up just below an integer (t < 0: a negative vote).
struct OrientationVote {
  int b0, b1;
  float t;  // in [0, 1]
};
inline OrientationVote split_orientation(float pos, int bins) {
  const int lo = pos < 0.f ? -1 : int(pos);  // truncation is the floor of a non-negative number
  const int b0 = lo < 0 ? bins - 1 : lo;
  return {b0, b0 + 1 == bins ? 0 : b0 + 1, pos - float(lo)};
}

class MotionMapHog {
 public:
  MotionMapHog(const DescriptorParams& descriptor, const WindowParams& window);

  // Values of one pooled window.
  int size() const;
  // The widths of the pooled vector's blocks, in order: each part's maps (values_per_map() each),
  // then the motion profile (hog_profile).
  std::vector<int> blocks() const;
  // `sequence`: window.length frames, oldest first, of the dmm descriptor's size. `out` is resized
  // to size(); no allocation once it has that size.
  void pool(const Eigen::VectorXf& sequence, Eigen::VectorXf& out);

 private:
  struct View {
    int offset, width, height;  // a map inside a frame: row-major, width x height cells
  };
  struct Crop {
    int x0, y0, x1, y1;  // cells [x0, x1) x [y0, y1)
  };

  void sum_frames(const Eigen::VectorXf& sequence, int first, int last, float* dst) const;
  Crop motion_crop(const float* map, const View& view) const;
  int energy_frame(int part, int parts, int length) const;  // pyramid_split = "energy": a part's first frame
  // Returns the crop's summed motion (for the profile).
  float describe(const float* map, const View& view, const Crop& crop, float* out) const;
  int values_per_map() const { return cells_ * cells_ * (bins_ > 0 ? bins_ : 1); }
  int parts() const { return (1 << levels_) - 1; }
  int profile_size() const { return profile_ ? parts() * 4 : 0; }  // 3 view shares + the frame share per part

  std::vector<View> maps_;  // front, side, top (motion), then the same for occupancy
  int frame_dim_, map_dim_, length_, levels_, cells_, bins_;
  bool crop_motion_;
  bool energy_split_;
  bool profile_;
  std::vector<float> cumulative_;  // pyramid_split = "energy": motion of frames [0, f)
  std::vector<float> sums_;                  // summed frames of each part (the whole window first)
  std::vector<std::pair<int, int>> ranges_;  // frames [first, last) of each part
  std::vector<Crop> crops_;          // per view (3)
  mutable std::vector<int> col_cell_, row_cell_;  // describe: cell of each crop column and row
  mutable std::vector<float> mag_, pos_;          // describe: one row's squared gradient magnitudes and bin positions
};

}  // namespace actiond::recognition
