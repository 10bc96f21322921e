#include "actiond/recognition/training.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>

namespace actiond::recognition {

void ClipFeatureCollector::add(uint32_t track, const flow::FlowCloud* flow, int label) {
  if (!flow || flow->size() == 0) return;
  auto it = tracks_.find(track);
  if (it == tracks_.end()) {
    Track t;
    for (const auto& v : variants_) t.descriptors.emplace_back(v);
    t.frames.resize(variants_.size());
    t.labels.resize(variants_.size());
    it = tracks_.emplace(track, std::move(t)).first;
  }
  Track& t = it->second;
  for (size_t v = 0; v < variants_.size(); ++v) {
    Eigen::VectorXf d;
    if (t.descriptors[v].compute(*flow, d)) t.frames[v].push_back(std::move(d)), t.labels[v].push_back(label);
  }
}

std::vector<FrameDescriptors> ClipFeatureCollector::main_track() const {
  const Track* best = nullptr;
  for (const auto& [id, t] : tracks_)
    if (!best || (!t.frames.empty() && t.frames[0].size() > best->frames[0].size())) best = &t;
  if (!best) return std::vector<FrameDescriptors>(variants_.size());
  return best->frames;
}

std::vector<DescriptorParams> training_views(const DescriptorParams& d, const ClassifierParams& c) {
  std::vector<DescriptorParams> out{d};
  if (c.augment_turn_deg > 0)
    for (double sign : {1.0, -1.0}) out.push_back(d), out.back().turn_deg = d.turn_deg + sign * c.augment_turn_deg;
  return out;
}

std::vector<DescriptorParams> test_views(const DescriptorParams& d, const ClassifierParams& c) {
  return c.test_turns ? training_views(d, c) : std::vector<DescriptorParams>{d};
}

void scene_sequences(const LabelledClip& clip, const WindowParams& window, const SceneWindows& how,
                     std::vector<Eigen::VectorXf>& sequences, std::vector<int>& labels) {
  const int n = int(clip.frames.size()), len = window.length, stride = std::max(1, how.stride > 0 ? how.stride : window.sliding_stride);
  if (int(clip.frame_labels.size()) != n) throw InputError("training: a scene track's labels do not match its frames");
  std::vector<int> idx(static_cast<size_t>(len));
  for (int s = 0; s + len <= n; s += stride) {
    const int first = clip.frame_labels[size_t(s)];
    bool unknown = false, mixed = false;
    for (int i = s; i < s + len; ++i) {
      unknown = unknown || clip.frame_labels[size_t(i)] < 0;
      mixed = mixed || clip.frame_labels[size_t(i)] != first;
    }
    if (unknown || (mixed && how.transition < 0)) continue;
    for (int i = 0; i < len; ++i) idx[size_t(i)] = s + i;
    sequences.push_back(gather_sequence(clip.frames, idx));
    labels.push_back(mixed ? how.transition : first);
  }
}

ActionModel train_model(const std::vector<const LabelledClip*>& clips, const std::vector<std::string>& classes,
                        const DescriptorParams& descriptor, const WindowParams& window,
                        const ClassifierParams& classifier, const std::string& trained_on,
                        const SceneWindows& scene_windows) {
  ActionModel m;
  m.descriptor = descriptor;
  m.window = window;
  m.classifier_params = classifier;
  m.classes = classes;
  m.trained_on = trained_on;
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (const LabelledClip* c : clips) {
    if (!c->frame_labels.empty()) {
      scene_sequences(*c, window, scene_windows, seqs, labels);
      continue;
    }
    for (auto& s : training_sequences(c->frames, window)) seqs.push_back(std::move(s)), labels.push_back(c->label);
  }
  if (seqs.empty()) throw InputError("training: no clip gave a descriptor (no person or no flow found)");
  m.train(seqs, labels);
  // The decoder's durations and order of actions, from the same scene tracks' truth; without
  // scenes, from the isolated clips' lengths (each clip one segment, with a start and an end of its
  // own; which action follows which stays uniform).
  std::vector<const std::vector<int>*> tracks;
  for (const LabelledClip* c : clips)
    if (!c->frame_labels.empty() && !c->augmented) tracks.push_back(&c->frame_labels);
  std::vector<std::vector<int>> clip_tracks;
  if (tracks.empty()) {
    for (const LabelledClip* c : clips)
      if (!c->augmented && c->label >= 0 && !c->frames.empty()) {
        // Unknown frames around the clip: its run has a start and an end, so its length counts.
        std::vector<int> l(c->frames.size() + 2, c->label);
        l.front() = l.back() = -3;  // a class no clip has: a boundary that is no segment
        clip_tracks.push_back(std::move(l));
      }
    for (const auto& l : clip_tracks) tracks.push_back(&l);
  }
  m.timing = TimingPriors::learn(tracks, int(classes.size()), scene_windows.transition, window.length);
  return m;
}

Prediction classify_clip(const ActionModel& model, const FrameDescriptors& frames,
                         const std::vector<const FrameDescriptors*>& turned) {
  Prediction out;
  out.scores.setZero(int(model.classes.size()));
  if (frames.empty()) return out;
  const WindowParams& w = model.window;
  std::vector<const FrameDescriptors*> views{&frames};
  views.insert(views.end(), turned.begin(), turned.end());
  if (w.train_sampling == Sampling::sliding && int(frames.size()) > w.length) {
    Prediction p;
    int n = 0;
    for (const FrameDescriptors* v : views)
      for (const auto& s : training_sequences(*v, w)) {
        model.predict(s, p);
        out.scores += p.scores;
        ++n;
      }
    out.scores /= float(n);
  } else {
    std::vector<Eigen::VectorXf> sequences;
    for (const FrameDescriptors* v : views) sequences.push_back(test_sequence(*v, w));
    model.predict(std::span<const Eigen::VectorXf>(sequences), out);
  }
  // A clip is one action: the transition class (if the model has one) cannot win.
  const int transition = model.class_index(kTransitionClass);
  if (transition >= 0) out.scores(transition) = 0;
  Eigen::Index best;
  out.confidence = out.scores.maxCoeff(&best);
  out.label = int(best);
  return out;
}

namespace {

// The descriptor cache: class names, then every clip (label, actor, frames, per-frame labels).
void put_u32(std::ostream& o, uint32_t v) { o.write(reinterpret_cast<const char*>(&v), 4); }
uint32_t get_u32(std::istream& in) {
  uint32_t v = 0;
  in.read(reinterpret_cast<char*>(&v), 4);
  if (!in) throw InputError("features file: truncated");
  return v;
}
void put_str(std::ostream& o, const std::string& s) { put_u32(o, uint32_t(s.size())), o.write(s.data(), std::streamsize(s.size())); }
// A count read from the file, refused above `limit` (a damaged file must not make us allocate much).
uint32_t get_count(std::istream& in, uint32_t limit) {
  const uint32_t n = get_u32(in);
  if (n > limit) throw InputError("features file: damaged (a count of " + std::to_string(n) + ")");
  return n;
}
std::string get_str(std::istream& in) {
  std::string s(get_count(in, 4096), '\0');
  in.read(s.data(), std::streamsize(s.size()));
  return s;
}
constexpr uint32_t kFeaturesMagic = 0x31464441;  // "ADF1"

// The descriptor section as one string, to check a features file against the config.
std::string descriptor_key(const DescriptorParams& d) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s %dx%dx%d occ %d %.3f facing %s min %d %d", enum_name(d.features).data(), d.nx, d.ny, d.nz,
                int(d.occupancy), d.occupancy_weight, enum_name(d.facing).data(), d.min_points, d.min_kinematic_points);
  std::string key = buf;
  // Only when set, so that features files written before the threshold existed still load.
  if (d.motion_threshold != 0) std::snprintf(buf, sizeof buf, " thr %.4f", d.motion_threshold), key += buf;
  return key;
}

}  // namespace

void save_features(const std::string& path, const std::vector<std::string>& classes, const DescriptorParams& params,
                   const std::vector<LabelledClip>& data) {
  std::ofstream o(path, std::ios::binary);
  put_u32(o, kFeaturesMagic), put_str(o, descriptor_key(params)), put_u32(o, uint32_t(classes.size()));
  for (const auto& c : classes) put_str(o, c);
  put_u32(o, uint32_t(std::count_if(data.begin(), data.end(), [](const LabelledClip& c) { return !c.augmented; })));
  for (const auto& c : data) {
    if (c.augmented) continue;  // recomputed from the flow only: not in the file
    put_u32(o, uint32_t(c.label)), put_str(o, c.actor), put_u32(o, uint32_t(c.frames.size()));
    put_u32(o, c.frames.empty() ? 0u : uint32_t(c.frames[0].size()));
    for (const auto& f : c.frames) o.write(reinterpret_cast<const char*>(f.data()), std::streamsize(f.size() * 4));
    put_u32(o, uint32_t(c.frame_labels.size()));
    for (int l : c.frame_labels) put_u32(o, uint32_t(l));
  }
  if (!o) throw InputError(path + ": cannot write");
}

std::vector<LabelledClip> load_features(const std::string& path, std::vector<std::string>& classes,
                                        const DescriptorParams& params) {
  const std::string descriptor = descriptor_key(params);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  if (get_u32(in) != kFeaturesMagic) throw InputError(path + ": not an actiond-train features file");
  if (std::string d = get_str(in); d != descriptor)
    throw InputError(path + ": descriptors computed with " + d + ", the config says " + descriptor);
  classes.resize(get_count(in, 4096));
  for (auto& c : classes) c = get_str(in);
  std::vector<LabelledClip> data(get_count(in, 1u << 20));
  for (auto& c : data) {
    c.label = int(get_u32(in)), c.actor = get_str(in);
    c.frames.resize(get_count(in, 1u << 24));
    const uint32_t dim = get_count(in, 1u << 16);
    for (auto& f : c.frames) {
      f.resize(dim);
      in.read(reinterpret_cast<char*>(f.data()), std::streamsize(dim * 4));
    }
    c.frame_labels.resize(get_count(in, 1u << 24));
    for (int& l : c.frame_labels) l = int(get_u32(in));
  }
  if (!in) throw InputError(path + ": truncated");
  return data;
}

}  // namespace actiond::recognition
