#pragma once
// A static camera knows its room (issue #20): a per-pixel model of the depth of the empty scene.
// Only what stands in front of it becomes a candidate person; the floor, walls, furniture and
// shelves the camera has learned never reach the clusterer, whatever their shape.
//
// Per sample of the detection grid (every stride-th row and column of the cloud) it keeps the
// background depth (0 = not known yet) and one candidate depth with a vote count. A depth seen
// again and again wins the votes (a depth that disagrees takes one away, so a pixel on a
// furniture edge, which flickers between two depths, learns the one it shows most):
// - where nothing is known, the candidate becomes the background after learn_s;
// - where the background is known, a farther candidate replaces it after reveal_s (what stood
//   there has left: the room behind a person who was there from the start), a nearer one only
//   after absorb_s (a chair moved and left there);
// - where a person is (the caller passes the pixels of this frame's tracked people) the votes
//   start again: a person who stands still, even from the first frame, is never learned; what
//   appears behind them once they have gone is the room, learned within a few frames.
// A sample is foreground when its depth is in front of the nearest background of itself and its
// four neighbours by more than a margin that grows with the square of the depth (the disparity
// noise and quantisation of a structured-light sensor), or when no background is known there.
#include "actiond/core/frame.hpp"
#include "actiond/perception/cloud_builder.hpp"
#include "actiond/perception/params.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace actiond::perception {

class BackgroundModel {
 public:
  // The samples are the points (row, col) of `builder`'s cloud with row and col multiples of
  // `stride` (the sources of the detection grid at that stride).
  BackgroundModel(const BackgroundParams& params, const CloudBuilder& builder, int stride);

  // Marks the samples of `frame` that are foreground (read them with foreground()).
  void classify(const Frame& frame);
  // Whether cloud point `src` (a grid source: row and column multiples of the stride) was
  // foreground in the last classify().
  bool foreground(uint32_t src) const {
    const uint32_t row = src / cloud_cols_, col = src % cloud_cols_;
    return fg_[size_t(row / stride_) * cols_ + col / stride_] != 0;
  }
  // Marks the cloud points `pixels` (a tracked person's) as a person's for the next update().
  void cover(std::span<const uint32_t> pixels);
  // Learns from `frame` at time t (seconds), except where cover() marked a person, then forgets
  // the marks.
  void update(const Frame& frame, double t);

  int cols() const { return cols_; }
  int rows() const { return rows_; }
  int stride() const { return stride_; }
  size_t known() const;  // samples with a background depth
  // Background depth per sample (row-major, metres, 0 = unknown): what is saved across restarts.
  std::span<const float> depth() const { return bg_; }
  // Takes a saved background (same cols() x rows(); else false and nothing changes); the votes
  // start again.
  bool restore(std::span<const float> depth);
  void reset();  // forgets everything

 private:
  float margin(float z) const { return margin0_ + margin2_ * z * z; }
  void vote(size_t k, float z);
  bool continues_room(int r, int c, float z) const;

  BackgroundParams params_;
  int stride_, cloud_cols_, first_col_, first_row_;
  int cols_, rows_;
  CloudBuilder::RawRange range_{};
  float unit_ = 0;  // the depth unit range_ was computed for
  const CloudBuilder* builder_;
  float margin0_, margin2_;
  std::vector<float> bg_, cand_;
  std::vector<uint16_t> votes_;
  std::vector<uint8_t> fg_, covered_;
  std::vector<uint8_t> after_person_;  // covered by a person until now; cand_ holds their depth
  double last_t_ = -1, frame_dt_ = 1.0 / 30;  // the frame interval, smoothed: seconds to frames
};

}  // namespace actiond::perception
