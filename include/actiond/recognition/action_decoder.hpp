#pragma once
// Online decoding of one track's per-frame class scores into action segments with a model of time
// (replaces the agree / release counters of ActionSegmenter, decoder.type = "hsmm").
//
// The model is a hidden semi-Markov model written as an HMM whose class states are chains
// (Rabiner 1989, VI.C): class c is min_c states in a row, so a segment lasts at least min_c
// frames, and the last state loops (a geometric tail, so the mean length is the learned mean);
// leaving a class goes to the first state of another with the learned next-segment
// probabilities (TimingPriors). The observation of a frame is the classifier's score vector
// (scores of a discriminative classifier used as scaled likelihoods, the hybrid HMM's usual
// approximation), raised to `emission_weight`.
//
// Viterbi with a fixed lag L: on every frame the best path is traced back L frames and the
// state there is final. A segment therefore starts (action_started) exactly L frames after its
// first decoded frame, dated at that frame, and a short burst of wrong scores inside a segment
// is absorbed instead of splitting it: the path may only leave a class for another one through
// its whole chain, and a stretch of the none class of at most bridge_frames between two stretches
// of the same action joins them. The traceback costs L steps a frame; everything is sized at construction,
// nothing is allocated per frame.
#include "actiond/recognition/action_segmenter.hpp"
#include "actiond/recognition/params.hpp"
#include "actiond/recognition/timing_priors.hpp"

#include <cstdint>
#include <vector>

namespace actiond::recognition {

class ActionDecoder {
 public:
  // `none`: the class that is no action (the model's transition class; -1 = none): it is decoded
  // like the others but never becomes a segment.
  ActionDecoder(const DecoderParams& params, const TimingPriors& priors, int none);

  // One frame: `scores` (one per class, summing to about 1) or null when this frame has no
  // prediction (no time passes for the model then: the frame is skipped). `label_t` is the time
  // the scores describe (<= t); events are emitted at t.
  void update(double t, double label_t, const float* scores, std::vector<SegmentEvent>& events);
  // Decides the frames still within the lag and ends the current segment (track lost, stream over).
  void finish(double t, std::vector<SegmentEvent>& events);

  int current() const { return current_; }
  double current_start() const { return start_t_; }
  float current_confidence() const { return conf_n_ ? float(conf_sum_ / conf_n_) : 0.f; }
  int states() const { return int(class_of_.size()); }
  int min_frames(int c) const { return length_[size_t(c)]; }

 private:
  void commit(double t, int state, int slot, float lag_confidence, std::vector<SegmentEvent>& events);
  void end(double t, std::vector<SegmentEvent>& events);
  // The class scores of ring slot `slot`.
  const float* slot_scores(int slot) const { return &ring_scores_[size_t(slot) * size_t(classes_)]; }

  DecoderParams params_;
  int classes_ = 0, none_ = -1;
  // The chains: class c's states are first_[c] .. first_[c] + length_[c] - 1.
  std::vector<int> first_, length_, class_of_;
  std::vector<float> log_stay_, log_leave_;  // per class, at its last state
  std::vector<float> log_next_;              // classes x classes: log P(next segment b | a)
  std::vector<float> delta_, scratch_;       // per state: the best path's log score
  // The last L + 1 frames: per state the predecessor on the best path (int16: chains are short),
  // the class scores and label times.
  std::vector<int16_t> ring_back_;
  std::vector<float> ring_scores_;
  std::vector<double> ring_t_;
  std::vector<int> path_;  // the traced-back path over the ring's frames (scratch)
  int lag_ = 0, slots_ = 1;
  long frames_ = 0;       // frames decoded
  long committed_ = 0;    // frames already final
  int current_ = -1;
  double start_t_ = 0, last_t_ = 0, conf_sum_ = 0, prev_end_ = -1e300;
  long conf_n_ = 0;
  int gap_ = 0;  // frames of the none class since the current segment's last frame
};

}  // namespace actiond::recognition
