#pragma once
// Continuous recognition for one track (thesis 6.2.2 sketches both rules and leaves them for
// later): a per-frame prediction becomes an action segment when the same label comes with at
// least min_confidence on agree_frames consecutive frames (or on agree_frames of the last
// agree_window frames: a vote that a label flickering with another still wins); the segment
// ends when another label starts that way, when release_frames frames pass without its label
// (confidently), or when the track ends. Each segment gives an action_started event (when it is decided, with the time of
// the first agreeing frame as its start) and an action_ended event (with duration and the mean
// confidence of the frames that carried its label).
#include "actiond/recognition/params.hpp"

#include <algorithm>
#include <array>
#include <vector>

namespace actiond::recognition {

struct SegmentEvent {
  bool started = true;   // false: ended
  int label = -1;
  double t = 0;          // when the event is emitted
  double start_t = 0;    // the segment's start (first agreeing frame)
  double duration = 0;   // ended: end - start (end = last frame with the label)
  float confidence = 0;  // started: mean over the agreeing run; ended: mean over the segment
};

class ActionSegmenter {
 public:
  static constexpr int kMaxWindow = 128;  // agree_window's bound: a fixed ring, no allocation per track
  explicit ActionSegmenter(const SegmenterParams& params)
      : params_(params),
        window_(params.agree_window >= params.agree_frames && params.agree_frames <= kMaxWindow
                    ? std::min(params.agree_window, kMaxWindow)
                    : 0) {}

  // label -1 = no prediction this frame. `label_t` (<= t): the time the label describes, e.g. the
  // middle of a classified window, which lags the frame by half the window. Segments start and end
  // at label times; events are emitted at t.
  void update(double t, double label_t, int label, float confidence, std::vector<SegmentEvent>& events);
  void update(double t, int label, float confidence, std::vector<SegmentEvent>& events) { update(t, t, label, confidence, events); }
  // Ends the current segment (track lost or stream over).
  void finish(double t, std::vector<SegmentEvent>& events);
  int current() const { return current_; }
  double current_start() const { return start_t_; }
  float current_confidence() const { return conf_n_ ? float(conf_sum_ / conf_n_) : 0.f; }

 private:
  void end(double t, std::vector<SegmentEvent>& events);
  void vote(double label_t, int label, float confidence);

  struct Vote { int label; float confidence; double t; };

  SegmenterParams params_;
  int run_label_ = -1, run_len_ = 0;
  double run_start_ = 0, run_conf_ = 0;
  // start_from argmax / gap: the best class since arg_start_; the label holding the stretch of
  // frames with only it or no label since gap_start_; the previous segment's end.
  int arg_label_ = -1, gap_label_ = -1, prev_label_ = -1;
  double arg_start_ = 0, gap_start_ = 0, nolabel_start_ = 0, prev_end_ = -1e300;
  bool seen_ = false;
  int current_ = -1, misses_ = 0;
  double start_t_ = 0, last_seen_t_ = 0, conf_sum_ = 0;
  int conf_n_ = 0;
  // agree_window >= agree_frames: the last `window_` labels (-1 = none or not confident).
  std::array<Vote, kMaxWindow> ring_{};
  int window_ = 0, ring_pos_ = 0, ring_n_ = 0;
};

}  // namespace actiond::recognition
