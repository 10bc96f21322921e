#include "actiond/recognition/action_segmenter.hpp"

#include <algorithm>

namespace actiond::recognition {

void ActionSegmenter::end(double t, std::vector<SegmentEvent>& events) {
  if (current_ < 0) return;
  (void)t;
  SegmentEvent e;
  e.started = false;
  e.label = current_;
  e.t = t;
  e.start_t = start_t_;
  e.duration = last_seen_t_ - start_t_;
  e.confidence = current_confidence();
  events.push_back(e);
  prev_end_ = last_seen_t_;
  current_ = -1, misses_ = 0, conf_sum_ = 0, conf_n_ = 0;
}

void ActionSegmenter::update(double t, double label_t, int label, float confidence, std::vector<SegmentEvent>& events) {
  const bool confident = label >= 0 && confidence >= params_.min_confidence;
  // Where the label became the best class (argmax), and where the stretch of frames holding only
  // it or no label began (gap): the earlier starts of start_from.
  if (label != arg_label_) arg_label_ = label, arg_start_ = label_t;
  if (label < 0 && (prev_label_ >= 0 || !seen_)) nolabel_start_ = label_t;
  if (label >= 0 && label != gap_label_) gap_label_ = label, gap_start_ = prev_label_ < 0 && seen_ ? nolabel_start_ : label_t;
  prev_label_ = label, seen_ = true;
  if (window_ > 0) {
    vote(label_t, confident ? label : -1, confidence);
  } else if (confident && label == run_label_) {
    ++run_len_, run_conf_ += confidence;
  } else if (confident) {
    run_label_ = label, run_len_ = 1, run_start_ = label_t, run_conf_ = confidence;
  } else {
    run_label_ = -1, run_len_ = 0, run_conf_ = 0;
  }

  if (current_ >= 0) {
    if (confident && label == current_) {
      misses_ = 0, last_seen_t_ = label_t, conf_sum_ += confidence, ++conf_n_;
    } else if (++misses_ >= params_.release_frames) {
      end(t, events);
    }
  }
  if (run_len_ >= params_.agree_frames && run_label_ != current_) {
    end(t, events);
    current_ = run_label_, start_t_ = run_start_, last_seen_t_ = label_t, misses_ = 0;
    if (params_.start_from == StartFrom::argmax && arg_label_ == current_) start_t_ = std::max(std::min(start_t_, arg_start_), prev_end_);
    if (params_.start_from == StartFrom::gap && gap_label_ == current_) start_t_ = std::max(std::min(start_t_, gap_start_), prev_end_);
    start_t_ = std::min(start_t_, run_start_);  // the previous end may lie inside the run: keep the run
    conf_sum_ = run_conf_, conf_n_ = run_len_;
    SegmentEvent e;
    e.started = true, e.label = current_, e.t = t, e.start_t = start_t_;
    e.confidence = float(run_conf_ / run_len_);
    events.push_back(e);
  }
}

// The vote: the run becomes this frame's label with its count, start (first occurrence) and
// summed confidence over the window. Only the label just added can newly reach agree_frames.
void ActionSegmenter::vote(double label_t, int label, float confidence) {
  ring_[ring_pos_] = {label, confidence, label_t};
  ring_pos_ = (ring_pos_ + 1) % window_, ring_n_ = std::min(ring_n_ + 1, window_);
  run_label_ = label, run_len_ = 0, run_conf_ = 0;
  if (label < 0) return;
  for (int i = ring_n_; i >= 1; --i) {  // oldest first
    const Vote& v = ring_[(ring_pos_ - i + window_) % window_];
    if (v.label != label) continue;
    if (run_len_++ == 0) run_start_ = v.t;
    run_conf_ += v.confidence;
  }
}

void ActionSegmenter::finish(double t, std::vector<SegmentEvent>& events) {
  end(t, events);
  run_label_ = -1, run_len_ = 0, ring_n_ = 0;
  arg_label_ = gap_label_ = prev_label_ = -1, seen_ = false, prev_end_ = -1e300;
}

}  // namespace actiond::recognition
