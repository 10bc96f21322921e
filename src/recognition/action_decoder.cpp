#include "actiond/recognition/action_decoder.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace actiond::recognition {

namespace {
constexpr float kImpossible = -1e30f;
constexpr float kScoreFloor = 1e-4f;  // a score of 0 is not proof: the log stays finite
}  // namespace

ActionDecoder::ActionDecoder(const DecoderParams& params, const TimingPriors& priors, int none)
    : params_(params), classes_(int(priors.short_frames.size())), none_(none) {
  if (classes_ < 1 || int(priors.mean_frames.size()) != classes_ || int(priors.next.size()) != classes_)
    throw InputError("decoder: the timing priors do not cover the classes");
  lag_ = std::max(0, params.lag_frames);
  slots_ = lag_ + 1;
  const size_t n = size_t(classes_);
  first_.resize(n), length_.resize(n), log_stay_.resize(n), log_leave_.resize(n), log_next_.resize(n * n);
  for (size_t c = 0; c < n; ++c) {
    const int len = std::clamp(int(std::lround(params.min_fraction * priors.short_frames[c])), 1,
                               std::max(1, params.max_min_frames));
    first_[c] = int(class_of_.size()), length_[c] = len;
    class_of_.insert(class_of_.end(), size_t(len), int(c));
    // The tail after the chain is geometric with the rest of the mean length.
    const double leave = std::clamp(1.0 / std::max(1.0, priors.mean_frames[c] - len + 1), 1e-4, 0.5);
    log_stay_[c] = float(std::log(1 - leave)), log_leave_[c] = float(std::log(leave));
    for (size_t b = 0; b < n; ++b) {
      const double p = b == c ? 0 : priors.next[c][b];
      log_next_[c * n + b] = p > 0 ? float(std::log(p)) : kImpossible;
    }
  }
  if (class_of_.size() > size_t(std::numeric_limits<int16_t>::max()))
    throw InputError("decoder: too many states (lower decoder.max_min_frames)");
  const size_t s = class_of_.size();
  delta_.assign(s, kImpossible), scratch_.assign(s, kImpossible);
  ring_back_.assign(size_t(slots_) * s, -1);
  ring_scores_.assign(size_t(slots_) * n, 0.f);
  ring_t_.assign(size_t(slots_), 0.0);
  path_.assign(size_t(slots_), 0);
}

void ActionDecoder::update(double t, double label_t, const float* scores, std::vector<SegmentEvent>& events) {
  if (!scores) return;
  const size_t n = size_t(classes_), s = class_of_.size();
  const int slot = int(frames_ % slots_);
  int16_t* back = &ring_back_[size_t(slot) * s];
  float* kept = &ring_scores_[size_t(slot) * n];
  for (size_t c = 0; c < n; ++c) kept[c] = scores[c];
  ring_t_[size_t(slot)] = label_t;
  float* next = scratch_.data();
  for (size_t d = 0; d < n; ++d) {
    const float e = float(params_.emission_weight) * std::log(std::max(scores[d], kScoreFloor));
    const int f = first_[d], len = length_[d], last = f + len - 1;
    if (frames_ == 0) {  // a track's first frame: any class may be under way
      for (int k = f; k <= last; ++k) next[k] = k == f ? e : kImpossible, back[k] = -1;
      continue;
    }
    // Into the chain's first state: from the end of another class's chain.
    float best = kImpossible;
    int from = -1;
    for (size_t c = 0; c < n; ++c) {
      if (c == d) continue;
      const int end = first_[c] + length_[c] - 1;
      const float v = delta_[size_t(end)] + log_leave_[c] + log_next_[c * n + d];
      if (v > best) best = v, from = end;
    }
    if (len == 1 && delta_[size_t(f)] + log_stay_[d] > best) best = delta_[size_t(f)] + log_stay_[d], from = f;
    next[f] = best + e, back[f] = int16_t(from);
    // Along the chain; its last state also loops.
    for (int k = f + 1; k <= last; ++k) {
      float v = delta_[size_t(k - 1)];
      int src = k - 1;
      if (k == last && delta_[size_t(k)] + log_stay_[d] > v) v = delta_[size_t(k)] + log_stay_[d], src = k;
      next[k] = v + e, back[k] = int16_t(src);
    }
  }
  // Scores relative to the best path, so they never run away over a long track.
  const float top = *std::max_element(scratch_.begin(), scratch_.end());
  for (size_t k = 0; k < s; ++k) delta_[k] = scratch_[k] - top;
  ++frames_;
  if (frames_ <= lag_) return;
  // The best path, traced back over the lag: its state lag frames ago is final.
  int state = int(std::max_element(delta_.begin(), delta_.end()) - delta_.begin());
  const long newest = frames_ - 1;
  for (long f = newest; f > newest - lag_; --f) {
    path_[size_t(f % slots_)] = state;
    state = ring_back_[size_t(f % slots_) * s + size_t(state)];
  }
  path_[size_t((newest - lag_) % slots_)] = state;
  // Each frame's best path may differ from the last one's, so the states committed one by one
  // would not be one path: a segment could last a frame whatever its minimum length. Paths that
  // disagree with what is now final are dropped, so every later path runs through it.
  for (size_t k = 0; k < s; ++k) {
    if (delta_[k] <= kImpossible) continue;
    int at = int(k);
    for (long f = newest; f > newest - lag_ && at >= 0; --f) at = ring_back_[size_t(f % slots_) * s + size_t(at)];
    if (at != state) delta_[k] = kImpossible;
  }
  // The confidence of a new segment: its class's mean score over the lag on that path.
  const int c = class_of_[size_t(state)];
  double sum = 0;
  int count = 0;
  for (long f = newest - lag_; f <= newest; ++f)
    if (class_of_[size_t(path_[size_t(f % slots_)])] == c) sum += slot_scores(int(f % slots_))[c], ++count;
  commit(t, state, int((newest - lag_) % slots_), float(sum / std::max(1, count)), events);
  ++committed_;
}

void ActionDecoder::commit(double t, int state, int slot, float lag_confidence, std::vector<SegmentEvent>& events) {
  const int c = class_of_[size_t(state)];
  const double label_t = ring_t_[size_t(slot)];
  const float score = slot_scores(slot)[c];
  if (c == none_) {
    // A short stretch of "no action" inside an action (the classifier's transition class on a few
    // windows) does not split it: the action ends when the stretch outlasts bridge_frames.
    if (current_ >= 0 && ++gap_ > params_.bridge_frames) end(t, events);
    return;
  }
  gap_ = 0;
  if (c == current_) {
    last_t_ = label_t, conf_sum_ += score, ++conf_n_;
    return;
  }
  end(t, events);
  current_ = c, start_t_ = std::max(label_t, prev_end_), last_t_ = label_t, conf_sum_ = score, conf_n_ = 1;
  SegmentEvent e;
  e.started = true, e.label = c, e.t = t, e.start_t = start_t_, e.confidence = lag_confidence;
  events.push_back(e);
}

void ActionDecoder::end(double t, std::vector<SegmentEvent>& events) {
  if (current_ < 0) return;
  SegmentEvent e;
  e.started = false, e.label = current_, e.t = t, e.start_t = start_t_;
  e.duration = last_t_ - start_t_, e.confidence = current_confidence();
  events.push_back(e);
  prev_end_ = last_t_;
  current_ = -1, conf_sum_ = 0, conf_n_ = 0;
}

void ActionDecoder::finish(double t, std::vector<SegmentEvent>& events) {
  if (frames_ > committed_) {
    // The frames within the lag are final now: the best path to the newest frame decides them.
    // The path must end where a segment may end (a chain's last state): the minimum length holds
    // at the end of a track too, so its last few frames do not become a fragment.
    const size_t s = class_of_.size();
    int state = int(std::max_element(delta_.begin(), delta_.end()) - delta_.begin());
    float best = kImpossible;
    for (size_t c = 0; c < size_t(classes_); ++c) {
      const int last = first_[c] + length_[c] - 1;
      if (delta_[size_t(last)] > best) best = delta_[size_t(last)], state = last;
    }
    for (long f = frames_ - 1; f >= committed_; --f) {
      path_[size_t(f % slots_)] = state;
      if (f > committed_) state = ring_back_[size_t(f % slots_) * s + size_t(state)];
    }
    for (long f = committed_; f < frames_; ++f) {
      const int st = path_[size_t(f % slots_)];
      commit(t, st, int(f % slots_), slot_scores(int(f % slots_))[class_of_[size_t(st)]], events);
    }
  }
  end(t, events);
  frames_ = committed_ = 0, prev_end_ = -1e300, gap_ = 0;
}

}  // namespace actiond::recognition
