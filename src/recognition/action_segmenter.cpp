#include "actiond/recognition/action_segmenter.hpp"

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
  current_ = -1, misses_ = 0, conf_sum_ = 0, conf_n_ = 0;
}

void ActionSegmenter::update(double t, double label_t, int label, float confidence, std::vector<SegmentEvent>& events) {
  const bool confident = label >= 0 && confidence >= params_.min_confidence;
  if (confident && label == run_label_) {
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
    conf_sum_ = run_conf_, conf_n_ = run_len_;
    SegmentEvent e;
    e.started = true, e.label = current_, e.t = t, e.start_t = start_t_;
    e.confidence = float(run_conf_ / run_len_);
    events.push_back(e);
  }
}

void ActionSegmenter::finish(double t, std::vector<SegmentEvent>& events) {
  end(t, events);
  run_label_ = -1, run_len_ = 0;
}

}  // namespace actiond::recognition
