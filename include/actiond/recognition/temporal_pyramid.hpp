#pragma once
// Temporal pooling of a window of frame descriptors (WindowParams::pooling).
//
// "concat" (thesis 6.2.2): the window is the `length` frame descriptors concatenated, oldest
// first; a 10-frame window keeps the order of the frames but not more than 10 of them.
// "pyramid": a temporal pyramid of means (as in the temporal pyramids of Wang et al. 2012 and
// the DMM papers' sums over the sequence): level 0 is the mean of all frames of the window,
// level l the means of its 2^l equal consecutive parts, levels 0 .. pyramid_levels - 1
// concatenated. The size no longer grows with the window, so a window can span a whole action
// (30-40 frames) and still be one short vector; with per-frame depth-motion terms
// (features = "dmm") level 0 is the window's depth motion map, divided by its length.
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

namespace actiond::recognition {

// Values of one pooled window of `frame_dim`-long frame descriptors.
int pooled_size(const WindowParams& window, int frame_dim);
// `sequence`: window.length frames of frame_dim values, oldest first. `out` is resized to
// pooled_size (no allocation when it already has that size).
void pool_sequence(const WindowParams& window, int frame_dim, const Eigen::VectorXf& sequence, Eigen::VectorXf& out);

}  // namespace actiond::recognition
