#include "actiond/recognition/training.hpp"

#include "actiond/core/error.hpp"

namespace actiond::recognition {

void ClipFeatureCollector::add(uint32_t track, const flow::FlowCloud* flow) {
  if (!flow || flow->size() == 0) return;
  auto it = tracks_.find(track);
  if (it == tracks_.end()) {
    Track t;
    for (const auto& v : variants_) t.descriptors.emplace_back(v);
    t.frames.resize(variants_.size());
    it = tracks_.emplace(track, std::move(t)).first;
  }
  Track& t = it->second;
  for (size_t v = 0; v < variants_.size(); ++v) {
    Eigen::VectorXf d;
    if (t.descriptors[v].compute(*flow, d)) t.frames[v].push_back(std::move(d));
  }
}

std::vector<FrameDescriptors> ClipFeatureCollector::main_track() const {
  const Track* best = nullptr;
  for (const auto& [id, t] : tracks_)
    if (!best || (!t.frames.empty() && t.frames[0].size() > best->frames[0].size())) best = &t;
  if (!best) return std::vector<FrameDescriptors>(variants_.size());
  return best->frames;
}

ActionModel train_model(const std::vector<const LabelledClip*>& clips, const std::vector<std::string>& classes,
                        const DescriptorParams& descriptor, const WindowParams& window,
                        const ClassifierParams& classifier, const std::string& trained_on) {
  ActionModel m;
  m.descriptor = descriptor;
  m.window = window;
  m.classifier_params = classifier;
  m.classes = classes;
  m.trained_on = trained_on;
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (const LabelledClip* c : clips)
    for (auto& s : training_sequences(c->frames, window)) seqs.push_back(std::move(s)), labels.push_back(c->label);
  if (seqs.empty()) throw InputError("training: no clip gave a descriptor (no person or no flow found)");
  m.train(seqs, labels);
  return m;
}

Prediction classify_clip(const ActionModel& model, const FrameDescriptors& frames) {
  Prediction out;
  out.scores.setZero(int(model.classes.size()));
  if (frames.empty()) return out;
  const WindowParams& w = model.window;
  if (w.train_sampling == "sliding" && int(frames.size()) > w.length) {
    WindowParams every = w;
    Prediction p;
    int n = 0;
    for (const auto& s : training_sequences(frames, every)) {
      model.predict(s, p);
      out.scores += p.scores;
      ++n;
    }
    out.scores /= float(n);
  } else {
    model.predict(test_sequence(frames, w), out);
    return out;
  }
  Eigen::Index best;
  out.confidence = out.scores.maxCoeff(&best);
  out.label = int(best);
  return out;
}

}  // namespace actiond::recognition
