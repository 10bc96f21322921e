#include "actiond/recognition/action_recognizer.hpp"

#include "actiond/core/headroom.hpp"
#include "actiond/recognition/training.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::recognition {

namespace {
const std::string kWalking = "walking", kJogging = "jogging", kRunning = "running", kStanding = "standing", kNone;
const std::vector<std::string> kCueLabels = {"standing", "walking",  "jogging",    "running",
                                             "crouching", "standing_up", "sitting"};

// The best class other than `skip_a` and `skip_b`, its confidence renormalised over the others.
void best_other(const Eigen::VectorXf& scores, int skip_a, int skip_b, Prediction& p) {
  float total = 0, best = -1;
  int best_c = -1;
  for (int c = 0; c < int(scores.size()); ++c) {
    if (c == skip_a || c == skip_b) continue;
    total += scores(c);
    if (scores(c) > best) best = scores(c), best_c = c;
  }
  if (best_c >= 0) p.label = best_c, p.confidence = total > 0 ? best / total : 0.f;
}

// The class scores as fusion left them: its label gets (at least) its confidence, the other
// classes share the rest in their old proportions. Writes into `out` (sized once per track).
const float* fused_scores(const Prediction& p, Eigen::VectorXf& out) {
  out = p.scores;
  if (p.label < 0 || p.label >= int(out.size())) return out.data();
  const float own = std::max(out(p.label), p.confidence), others = out.sum() - out(p.label);
  if (others > 0) out *= (1 - own) / others;
  out(p.label) = own;
  return out.data();
}
}  // namespace

ActionRecognizer::ActionRecognizer(const RecognitionParams& params, std::shared_ptr<const ActionModel> model)
    : params_(params), model_(std::move(model)) {
  if (model_) {
    // The model's own descriptor and window parameters (check_fits has compared them with the
    // config where the daemon loads the model).
    params_.descriptor = model_->descriptor;
    params_.window.length = model_->window.length;
    labels_ = model_->classes;
  } else {
    labels_ = kCueLabels;
  }
  transition_ = label_index(kTransitionClass);
  std::vector<VoxelDescriptor> views;
  for (const DescriptorParams& d : model_ ? test_views(params_.descriptor, model_->classifier_params)
                                          : std::vector<DescriptorParams>{params_.descriptor})
    views.emplace_back(d);
  const int dim = views[0].size();
  std::vector<RollingWindow> windows(views.size(), RollingWindow(params_.window.length, dim));
  spare_.reserve(2 * kWarmPeople + 16);  // the pool's own list
  const int classes = int(labels_.size());
  fresh_ = std::make_unique<Track>(Track{std::move(views), std::move(windows),
                                         GlobalCues(params_.global_cues), ActionSegmenter(params_.segmenter),
                                         ActionDecoder(params_.decoder, timing(classes), transition_),
                                         {}, Eigen::VectorXf(dim), {}, {}, false, 0.0, 0, 0.0,
                                         Eigen::VectorXf::Zero(classes)});
  // Warm capacity (core/headroom.hpp): kWarmPeople track states in the pool, each descriptor
  // with room for kWarmPoints points.
  reserved_points_ = kWarmPoints;
  for (uint32_t i = 0; i < uint32_t(kWarmPeople); ++i) {
    auto it = tracks_.emplace(i, *fresh_).first;
    Track& tr = it->second;
    reserve_points(tr, reserved_points_);
    tr.cues.reserve();
    tr.sequences.assign(tr.windows.size(), Eigen::VectorXf(Eigen::Index(params_.window.length) * dim));
    if (model_) tr.smoothed.resize(Eigen::Index(model_->classes.size()));
    spare_.push_back(tracks_.extract(it));
  }
  seg_events_.reserve(8);
  const size_t warm_sequences = size_t(kWarmPeople) * fresh_->windows.size();
  frame_tracks_.reserve(kWarmPeople), frame_batch_.reserve(kWarmPeople);
  batch_sequences_.reserve(warm_sequences);
  if (model_) {
    // One batch of kWarmPeople still windows, so that the model's batch buffers and the
    // predictions' scores have their room before the first frame.
    const std::vector<Eigen::VectorXf> still(warm_sequences, Eigen::VectorXf::Zero(model_->sequence_size()));
    for (const auto& s : still) batch_sequences_.push_back(&s);
    batch_predictions_.resize(kWarmPeople);
    model_->predict(batch_sequences_, int(fresh_->windows.size()), batch_predictions_);
    batch_sequences_.clear();
  }
}

TimingPriors ActionRecognizer::timing(int classes) const {
  // A model made in code (not trained, not loaded) may have none: the fallback then.
  if (model_ && int(model_->timing.short_frames.size()) == classes) return model_->timing;
  return TimingPriors::fallback(classes);
}

ActionRecognizer::Tracks::iterator ActionRecognizer::add_track(uint32_t id) {
  if (spare_.empty()) {
    auto it = tracks_.emplace(id, *fresh_).first;  // a copy has no spare capacity: reserve it
    it->second.status.track = id;
    reserve_points(it->second, reserved_points_);
    return it;
  }
  Tracks::node_type node = std::move(spare_.back());
  spare_.pop_back();
  node.key() = id;
  // A recycled track starts from the fresh state. Copy-assignment keeps each member's storage
  // (vectors, strings), so this allocates nothing; frame and sequence are scratch, overwritten
  // before they are read, and smoothed is unused until has_smoothed. (A member added to Track
  // must be reset here too.)
  Track& tr = node.mapped();
  tr.descriptors = fresh_->descriptors;
  tr.windows = fresh_->windows;
  tr.cues = fresh_->cues;
  tr.segmenter = fresh_->segmenter;
  tr.decoder = fresh_->decoder;
  tr.status = fresh_->status;
  tr.status.track = id;
  tr.has_smoothed = false, tr.smoothed_t = 0, tr.moved = 0;
  return tracks_.insert(std::move(node)).position;
}

void ActionRecognizer::reserve_points(Track& tr, size_t points) {
  for (VoxelDescriptor& d : tr.descriptors) d.reserve(points);
}

int ActionRecognizer::label_index(const std::string& name) const {
  for (size_t i = 0; i < labels_.size(); ++i)
    if (labels_[i] == name) return int(i);
  return -1;
}

void ActionRecognizer::smooth(Track& tr, double t, Prediction& p) const {
  const double tau = params_.segmenter.smoothing_s;
  if (tau <= 0 || p.scores.size() == 0) return;
  if (!tr.has_smoothed || tr.smoothed.size() != p.scores.size() || t - tr.smoothed_t > 4 * tau) {
    tr.smoothed = p.scores;  // first prediction, or after a long gap: start afresh
    tr.has_smoothed = true;
  } else {
    const float a = float(1.0 - std::exp(-(t - tr.smoothed_t) / tau));
    tr.smoothed += a * (p.scores - tr.smoothed);
  }
  tr.smoothed_t = t;
  Eigen::Index best = 0;
  p.confidence = tr.smoothed.maxCoeff(&best);
  p.label = int(best);
  p.scores = tr.smoothed;
}

void ActionRecognizer::fuse(Track& tr, Prediction& p) const {
  const GlobalCues& cues = tr.cues;
  const Fusion fusion = params_.segmenter.fusion;
  if (fusion == Fusion::off || p.label < 0) return;
  const int sit = label_index("sitting_down"), up = label_index("getting_up");
  if ((fusion == Fusion::posture || fusion == Fusion::state) && cues.has_velocity() && sit >= 0 && up >= 0) {
    // Sitting down lowers the centroid and getting up raises it; the flow of a nearly still
    // seated person is the same for both.
    const float vz = cues.velocity().z(), rate = float(params_.global_cues.vertical_rate);
    if (vz < -rate) tr.moved = -1;
    else if (vz > rate) tr.moved = 1;
    if (p.label == sit || p.label == up) {
      int want = vz < -rate ? sit : vz > rate ? up : p.label;
      if (fusion == Fusion::state && want == p.label) {
        // Still: a seated person (low box) is at the end of sitting down or the start of getting
        // up, whichever the last vertical motion says; a person standing tall and still does
        // neither (getting up needs a seat, sitting down a lowering).
        if (!cues.lowered()) want = -1;
        else if (tr.moved != 0) want = tr.moved < 0 ? sit : up;
      }
      if (want < 0) {
        best_other(p.scores, sit, up, p);
      } else if (want != p.label) {
        p.label = want;
        p.confidence = std::max(p.scores(want), p.confidence);
      }
    }
  }
  if (cues.label().empty()) return;
  // The cues' label is one rule's answer, and the vertical-velocity and seated rules win over the
  // speed: a walker's bobbing centroid reads as crouching or standing_up, a wave's raised arm
  // lifts the standing height so the person reads as seated (on the selection scenes the label
  // said walking on 47 % of the walking frames, while the speed was >= 2.5 km/h on 83 % of them
  // and below 1 km/h on 72-97 % of every other class's). locomotion_cue = speed reads the speed.
  const bool by_speed = params_.segmenter.locomotion_cue == LocomotionCue::speed;
  const float kmh = cues.speed_kmh();
  const GlobalCuesParams& g = params_.global_cues;
  const std::string& cue = !by_speed ? cues.label()
                           : kmh >= params_.segmenter.locomotion_min_kmh
                               ? (kmh < g.walking_max_kmh ? kWalking : kmh < g.jogging_max_kmh ? kJogging : kRunning)
                           : kmh < params_.segmenter.still_max_kmh ? kStanding
                                                                    : kNone;
  // A person who sits down, waves or points shifts the centroid too, at about 1 km/h: only a
  // clear walking speed overrides the classifier (whose own locomotion classes still count).
  if (GlobalCues::is_locomotion(cue) && kmh >= params_.segmenter.locomotion_min_kmh) {
    // The class of that name, else the next slower locomotion class the model knows.
    static constexpr const char* order[] = {"running", "jogging", "walking"};
    auto it = std::find(std::begin(order), std::end(order), cue);
    for (; it != std::end(order); ++it) {
      int c = label_index(*it);
      if (c >= 0) {
        p.label = c;
        p.confidence = std::max(p.scores(c), 0.9f);
        return;
      }
    }
  } else if ((cue == "standing" || cue == "sitting") && GlobalCues::is_locomotion(labels_[size_t(p.label)])) {
    float total = 0, best = -1;
    int best_c = -1;
    for (int c = 0; c < int(labels_.size()); ++c) {
      if (GlobalCues::is_locomotion(labels_[size_t(c)])) continue;
      total += p.scores(c);
      if (p.scores(c) > best) best = p.scores(c), best_c = c;
    }
    if (best_c >= 0) {
      p.label = best_c;
      p.confidence = total > 0 ? best / total : 0.f;
    }
  }
}

void ActionRecognizer::emit(uint32_t track, const std::vector<SegmentEvent>& seg, std::vector<ActionEvent>& events) const {
  for (const SegmentEvent& s : seg) {
    ActionEvent e;
    e.type = s.started ? "action_started" : "action_ended";
    e.track = track;
    e.action = labels_[size_t(s.label)];
    e.t = s.t, e.start_t = s.start_t, e.duration = s.duration, e.confidence = s.confidence;
    events.push_back(std::move(e));
  }
}

void ActionRecognizer::update(double t, const std::vector<TrackInput>& inputs, std::vector<ActionEvent>& events) {
  // First every track's cues, descriptors and window; then the full windows of all tracks
  // classified at once (one pass over the model's matrices per frame, not per person); then per
  // track the smoothing, fusion and segmenter, in input order.
  frame_tracks_.clear(), frame_batch_.clear(), batch_sequences_.clear();
  for (const TrackInput& in : inputs) {
    auto it = tracks_.find(in.track);
    if (it == tracks_.end()) it = add_track(in.track);
    if (in.flow && in.flow->size() > reserved_points_) {
      // All tracks' descriptors are kept at the largest cloud seen, plus headroom (as the flow's
      // buffers are, flow::SceneFlow): any person may be the next to have it.
      reserved_points_ = 2 * in.flow->size();
      for (auto& [id, other] : tracks_) reserve_points(other, reserved_points_);
      for (auto& node : spare_) reserve_points(node.mapped(), reserved_points_);
    }
    Track& tr = it->second;
    tr.status.last_seen = t;
    tr.cues.update(t, in.centroid, in.box);
    tr.status.cue_label = tr.cues.label();
    tr.status.speed_kmh = tr.cues.speed_kmh();
    tr.label_t = t;
    int batch = -1;
    if (model_) {
      // The views see the same points: all of them have a descriptor this frame, or none.
      if (in.flow && in.flow->size() > 0)
        for (size_t v = 0; v < tr.descriptors.size(); ++v)
          if (tr.descriptors[v].compute(*in.flow, tr.frame.data())) tr.windows[v].push(tr.frame.data(), t);
      if (tr.windows[0].full()) {
        if (params_.segmenter.label_time == LabelTime::window) tr.label_t = tr.windows[0].middle_time();
        tr.sequences.resize(tr.windows.size());
        batch = int(batch_sequences_.size() / tr.windows.size());
        for (size_t v = 0; v < tr.windows.size(); ++v) {
          tr.windows[v].sequence(tr.sequences[v]);
          batch_sequences_.push_back(&tr.sequences[v]);
        }
      }
    }
    frame_tracks_.push_back(&tr);
    frame_batch_.push_back(batch);
  }
  if (!batch_sequences_.empty()) {
    const size_t views = fresh_->windows.size(), windows = batch_sequences_.size() / views;
    if (batch_predictions_.size() < windows) batch_predictions_.resize(2 * windows);
    model_->predict(batch_sequences_, int(views), std::span<Prediction>(batch_predictions_).first(windows));
  }
  for (size_t i = 0; i < inputs.size(); ++i) {
    Track& tr = *frame_tracks_[i];
    int label = -1;
    float conf = 0;
    const float* observed = nullptr;
    if (frame_batch_[i] >= 0) {
      Prediction& p = batch_predictions_[size_t(frame_batch_[i])];
      tr.status.classifier_label = p.label >= 0 ? labels_[size_t(p.label)] : "";
      smooth(tr, t, p);
      fuse(tr, p);
      label = p.label, conf = p.confidence;
      if (decoding()) observed = fused_scores(p, tr.observed);
      // Between two actions: no label, so the current action ends after release_frames.
      if (label == transition_) label = -1, conf = 0;
    } else if (!model_ && !tr.cues.label().empty()) {
      label = label_index(tr.cues.label()), conf = 1.f;
    }
    tr.status.frame_label = label >= 0 ? labels_[size_t(label)] : "";
    tr.status.frame_confidence = conf;

    seg_events_.clear();
    if (decoding()) {
      tr.decoder.update(t, tr.label_t, observed, seg_events_);
      tr.status.action_confidence = tr.decoder.current_confidence();
      tr.status.action_start = tr.decoder.current_start();
    } else {
      tr.segmenter.update(t, tr.label_t, label, conf, seg_events_);
      tr.status.action_confidence = tr.segmenter.current_confidence();
      tr.status.action_start = tr.segmenter.current_start();
    }
    emit(inputs[i].track, seg_events_, events);
    const int cur = decoding() ? tr.decoder.current() : tr.segmenter.current();
    tr.status.action = cur >= 0 ? labels_[size_t(cur)] : "";
  }
  // Tracks unseen for track_timeout_s end their action and are forgotten.
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (t - it->second.status.last_seen > params_.segmenter.track_timeout_s) {
      seg_events_.clear();
      it->second.segmenter.finish(t, seg_events_);
      it->second.decoder.finish(t, seg_events_);
      emit(it->first, seg_events_, events);
      spare_.push_back(tracks_.extract(it++));
    } else {
      ++it;
    }
  }
}

void ActionRecognizer::finish(double t, std::vector<ActionEvent>& events) {
  for (auto& [id, tr] : tracks_) {
    seg_events_.clear();
    tr.segmenter.finish(t, seg_events_);
    tr.decoder.finish(t, seg_events_);
    emit(id, seg_events_, events);
    tr.status.action.clear();
  }
}

const TrackStatus* ActionRecognizer::status_of(uint32_t track) const {
  auto it = tracks_.find(track);
  return it == tracks_.end() ? nullptr : &it->second.status;
}

std::vector<TrackStatus> ActionRecognizer::status() const {
  std::vector<TrackStatus> out;
  for (const auto& [id, tr] : tracks_) out.push_back(tr.status);
  return out;
}

}  // namespace actiond::recognition
