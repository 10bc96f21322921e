#pragma once
// Sequences of frame descriptors (thesis 6.2.2): `length` consecutive descriptors concatenated
// into one vector, oldest first.
//
// Training (thesis Table 6.1) turns a clip of n frame descriptors into sequences:
// - n < length: window-centred interpolation: the clip is stretched over the window by linear
//   interpolation in time (output frame i samples the clip at i (n-1)/(length-1));
// - n == length: the clip as is;
// - n > length: "window" = the centred run of `length` frames; "uniform" = frames picked at a
//   uniform interval over the whole clip; "mixed" = a centred run of mixed_span x length frames,
//   picked uniformly; "sliding" (ours) = every run of `length` consecutive frames, sliding_stride
//   apart, which is exactly what the rolling window sees during continuous recognition.
// Recognition uses RollingWindow: the last `length` descriptors of a track.
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

#include <vector>

namespace actiond::recognition {

using FrameDescriptors = std::vector<Eigen::VectorXf>;

// The sequences one training clip gives (empty when the clip has no frames).
std::vector<Eigen::VectorXf> training_sequences(const FrameDescriptors& clip, const WindowParams& params);
// One sequence per clip for isolated-clip tests: sliding falls back to "window" (the thesis
// test phase: a centred window when the clip is longer than the window).
Eigen::VectorXf test_sequence(const FrameDescriptors& clip, const WindowParams& params);
// Linear interpolation of the clip to `length` frames (concatenated).
Eigen::VectorXf interpolate_sequence(const FrameDescriptors& clip, int length);
// The frames at the given indices, concatenated.
Eigen::VectorXf gather_sequence(const FrameDescriptors& clip, const std::vector<int>& indices);
// Indices of the Table 6.1 samplings of n frames down to `length` (n >= length).
std::vector<int> window_indices(int n, int length);
std::vector<int> uniform_indices(int n, int length);
std::vector<int> mixed_indices(int n, int length, int span);

// The last `length` descriptors of one track and their times, in a ring buffer (no allocation
// after construction).
class RollingWindow {
 public:
  RollingWindow(int length, int descriptor_size);
  void push(const float* descriptor, double t = 0);
  void clear() { count_ = 0, head_ = 0; }
  bool full() const { return count_ == length_; }
  int count() const { return count_; }
  // Writes the sequence, oldest first; only meaningful when full().
  void sequence(Eigen::VectorXf& out) const;
  // Halfway between the oldest and the newest frame's time: what a label of the window describes.
  double middle_time() const;

 private:
  int length_, dim_;
  int count_ = 0, head_ = 0;  // head_: slot of the next push
  std::vector<float> ring_;
  std::vector<double> times_;
};

}  // namespace actiond::recognition
