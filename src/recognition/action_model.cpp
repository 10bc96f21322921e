#include "actiond/recognition/action_model.hpp"

#include "actiond/core/error.hpp"
#include "actiond/recognition/motion_map_hog.hpp"
#include "actiond/recognition/temporal_pyramid.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"
#include "json_matrix.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include <tuple>
#include <type_traits>

namespace actiond::recognition {

namespace {

// The model file's descriptor, window and classifier_params sections are their structs' field
// lists (params.hpp): every setting under its config key, a choice by its name.
template <class P>
nlohmann::json params_json(const P& p) {
  nlohmann::json j = nlohmann::json::object();
  P::fields([&](const char* key, auto member, const auto&...) {
    if constexpr (NamedEnum<std::remove_cvref_t<decltype(p.*member)>>) j[key] = json_io::name(p.*member);
    else j[key] = p.*member;
  });
  return j;
}

// Reads a section into `p`, each value checked against the range the config allows. A key that
// is absent keeps the value `p` has (what models written before that key existed did), unless
// the file must have it (`required`: the keys of the first model files).
template <class P>
void read_params(const nlohmann::json& j, const std::string& where, std::initializer_list<std::string_view> required,
                 P& p) {
  P::fields([&](const char* key, auto member, const auto&... range_and_comment) {
    using T = std::remove_cvref_t<decltype(p.*member)>;
    if (!j.contains(key)) {
      if (std::find(required.begin(), required.end(), key) != required.end())
        throw InputError("model file: " + where + ": missing field \"" + key + "\"");
      return;
    }
    const T v = json_io::get<T>(j, key, where);
    if constexpr (sizeof...(range_and_comment) == 3) {  // a number: lo, hi, comment
      const auto [lo, hi, comment] = std::tuple(range_and_comment...);
      if (!(v >= lo && v <= hi)) {
        std::ostringstream e;
        e << "model file: " << where << "." << key << ": " << v << " is out of range [" << lo << ", " << hi << "]";
        throw InputError(e.str());
      }
    }
    p.*member = v;
  });
}

// What a model and the config must agree on for the model's samples to be comparable: the
// window without its training-only settings and those of a pooling not in use (set to defaults).
WindowParams feature_window(WindowParams w) {
  const WindowParams d;
  w.train_sampling = d.train_sampling, w.mixed_span = d.mixed_span, w.sliding_stride = d.sliding_stride;
  if (w.pooling == Pooling::concat) w.pyramid_levels = d.pyramid_levels;
  if (w.pooling != Pooling::hog)
    w.hog_cells = d.hog_cells, w.hog_bins = d.hog_bins, w.hog_crop = d.hog_crop, w.pyramid_split = d.pyramid_split,
    w.hog_profile = d.hog_profile;
  return w;
}

}  // namespace

int ActionModel::sequence_size() const { return VoxelDescriptor(descriptor).size() * window.length; }
int ActionModel::feature_size() const {
  if (window.pooling == Pooling::hog) return MotionMapHog(descriptor, window).size();
  return pooled_size(window, VoxelDescriptor(descriptor).size());
}

void ActionModel::pool(const Eigen::VectorXf& sequence, Eigen::VectorXf& out) const {
  if (window.pooling != Pooling::hog) return pool_sequence(window, int(sequence.size()) / std::max(1, window.length), sequence, out);
  if (!hog_) hog_ = std::make_unique<MotionMapHog>(descriptor, window);  // once: its buffers are reused
  hog_->pool(sequence, out);
}

std::vector<int> ActionModel::feature_blocks() const {
  if (window.pooling == Pooling::hog) return MotionMapHog(descriptor, window).blocks();
  return {feature_size()};
}

int ActionModel::class_index(const std::string& name) const {
  for (size_t i = 0; i < classes.size(); ++i)
    if (classes[i] == name) return int(i);
  return -1;
}

void ActionModel::train(const std::vector<Eigen::VectorXf>& seqs, const std::vector<int>& labels) {
  const int d = sequence_size();
  if (window.pooling == Pooling::hog && descriptor.features != Features::dmm)
    throw InputError("training: window.pooling = \"hog\" needs descriptor.features = \"dmm\"");
  hog_.reset();
  if (seqs.empty()) throw InputError("training: no sequences");
  if (seqs.size() != labels.size()) throw InputError("training: sequences and labels differ in number");
  Eigen::MatrixXf X(Eigen::Index(seqs.size()), feature_size());
  for (size_t i = 0; i < seqs.size(); ++i) {
    if (seqs[i].size() != d)
      throw InputError("training: sequence " + std::to_string(i) + " has " + std::to_string(seqs[i].size()) +
                       " values, expected " + std::to_string(d));
    pool(seqs[i], x_);
    // A non-finite feature would be written into the model (and refused when it is loaded).
    if (!x_.allFinite()) throw InputError("training: sequence " + std::to_string(i) + " pools to a non-finite feature");
    X.row(Eigen::Index(i)) = x_.transpose();
  }
  normaliser = SequenceNormaliser{};
  normaliser.kind = window.normalisation;
  normaliser.fit(X);
  normaliser.apply_rows(X);
  pca = Pca{};
  if (classifier_params.pca_variance > 0) {
    pca.fit(X, classifier_params.pca_variance, classifier_params.pca_max_components, uint64_t(classifier_params.seed));
    X = pca.project_rows(X);
  }
  classifier = make_classifier(classifier_params);
  // The pooling's blocks, for a classifier that compares them one by one; after a PCA there are none.
  if (!pca.enabled()) classifier->set_blocks(feature_blocks());
  classifier->fit(X, labels, int(classes.size()));
  sequences = int(seqs.size());
}

void ActionModel::predict(const Eigen::VectorXf& sequence, Prediction& out) const {
  pool(sequence, x_);
  normaliser.apply(x_);
  if (pca.enabled()) {
    pca.project(x_, z_);
    classifier->predict(z_, out);
  } else {
    classifier->predict(x_, out);
  }
}

void ActionModel::predict(std::span<const Eigen::VectorXf> views, Prediction& out) const {
  if (views.empty()) {
    out = Prediction{};
    return;
  }
  view_ptrs_.clear();
  for (const Eigen::VectorXf& v : views) view_ptrs_.push_back(&v);
  predict(view_ptrs_, int(views.size()), std::span<Prediction>(&out, 1));
}

void ActionModel::predict(std::span<const Eigen::VectorXf* const> sequences, int views, std::span<Prediction> out) const {
  views = std::max(views, 1);
  const size_t n = std::min(sequences.size(), out.size() * size_t(views));
  if (n == 0) return;
  // The features side by side, projected in one pass over the PCA matrix (the same product as
  // Pca::project, column by column), then classified in one pass where the classifier can.
  size_t d = 0;
  for (size_t i = 0; i < n; ++i) {
    pool(*sequences[i], x_);
    normaliser.apply(x_);
    d = size_t(x_.size());  // feature_size(), without building a pooling to ask it
    if (batch_x_.size() < d * n) batch_x_.resize(2 * d * n);
    std::copy(x_.data(), x_.data() + d, batch_x_.data() + i * d);
  }
  const float* features = batch_x_.data();
  if (pca.enabled()) {
    const size_t k = size_t(pca.components.rows());
    if (batch_z_.size() < k * n) batch_z_.resize(2 * k * n);
    pca.project_columns(batch_x_.data(), int(n), batch_z_.data());
    features = batch_z_.data();
  }
  if (columns_.size() < n) columns_.resize(2 * n);
  classifier->predict_columns(features, int(n), std::span<Prediction>(columns_).first(n));
  // Each window: the mean of its views' class scores.
  for (size_t b = 0; b < n / size_t(views); ++b) {
    Prediction& o = out[b];
    o.scores = columns_[b * size_t(views)].scores;
    for (int v = 1; v < views; ++v) o.scores += columns_[b * size_t(views) + size_t(v)].scores;
    o.scores /= float(views);
    Eigen::Index best = 0;
    o.confidence = o.scores.maxCoeff(&best);
    o.label = int(best);
  }
}

void ActionModel::save(const std::string& path) const {
  if (!classifier) throw InputError(path + ": cannot save an untrained model");
  nlohmann::json j;
  j["format"] = "actiond-action-model";
  j["version"] = kVersion;
  j["classes"] = classes;
  j["descriptor"] = params_json(descriptor);
  j["window"] = params_json(window);
  j["classifier_params"] = params_json(classifier_params);
  j["trained_on"] = trained_on;
  j["sequences"] = sequences;
  j["normaliser"] = {{"kind", json_io::name(normaliser.kind)}};
  if (normaliser.kind == Normalisation::zscore) {
    j["normaliser"]["mean"] = json_io::matrix(normaliser.mean);
    j["normaliser"]["inv_std"] = json_io::matrix(normaliser.inv_std);
  }
  j["pca"] = {{"mean", json_io::matrix(pca.mean)},
              {"components", json_io::matrix(pca.components)},
              {"variances", json_io::matrix(pca.variances)}};
  classifier->to_json(j["classifier"]);
  if (timing.learned) j["timing"] = timing.json();  // only when learned: a model without scenes stays as it was
  const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(j);
  std::ofstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open for writing");
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!f) throw InputError(path + ": write failed");
}

ActionModel ActionModel::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open the model file");
  // CBOR (what save() writes), or the JSON text of model files written before 2026-12-21.
  nlohmann::json j;
  const bool json_text = f.peek() == '{';
  try {
    j = json_text ? nlohmann::json::parse(f) : nlohmann::json::from_cbor(f);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not a model file (" + (json_text ? "JSON" : "CBOR") + ": " + e.what() + ")");
  }
  try {
    using json_io::get;
    if (!j.is_object() || j.value("format", "") != "actiond-action-model")
      throw InputError("model file: expected \"format\": \"actiond-action-model\"");
    int version = get<int>(j, "version", "model");
    if (version != kVersion)
      throw InputError("model file: version " + std::to_string(version) + ", this actiond reads version " +
                       std::to_string(kVersion));
    ActionModel m;
    m.classes = get<std::vector<std::string>>(j, "classes", "model");
    read_params(json_io::field(j, "descriptor", "model"), "descriptor",
                {"nx", "ny", "nz", "features", "occupancy", "occupancy_weight", "facing", "min_points",
                 "min_kinematic_points"},
                m.descriptor);
    {
      // dmm has three maps of the grid's faces, not a grid of cells: its limit is on the maps.
      const auto& g = m.descriptor;
      const long cells = g.features == Features::dmm ? long(g.nx) * g.nz + long(g.ny) * g.nz + long(g.nx) * g.ny
                                                     : long(g.nx) * g.ny * g.nz;
      if (cells > (g.features == Features::dmm ? 16384 : 4096))
        throw InputError("model file: descriptor: grid size out of range");
    }
    // Models written before temporal pooling and the energy split concatenate, and split by frames.
    m.window.pooling = Pooling::concat, m.window.pyramid_split = PyramidSplit::frames;
    read_params(json_io::field(j, "window", "model"), "window",
                {"length", "train_sampling", "mixed_span", "sliding_stride", "normalisation"}, m.window);
    if (m.window.pooling == Pooling::hog && m.descriptor.features != Features::dmm)
      throw InputError("model file: window.pooling hog needs descriptor.features dmm");
    if (j.contains("classifier_params")) read_params(j["classifier_params"], "classifier_params", {}, m.classifier_params);
    m.trained_on = j.value("trained_on", "");
    m.sequences = j.value("sequences", 0);
    const int dim = m.feature_size();
    const auto& nj = json_io::field(j, "normaliser", "model");
    m.normaliser.kind = get<Normalisation>(nj, "kind", "normaliser");
    if (m.normaliser.kind == Normalisation::zscore) {
      m.normaliser.mean = json_io::read_matrix<Eigen::VectorXf>(nj, "mean", "normaliser");
      m.normaliser.inv_std = json_io::read_matrix<Eigen::VectorXf>(nj, "inv_std", "normaliser");
      if (m.normaliser.mean.size() != dim || m.normaliser.inv_std.size() != dim)
        throw InputError("model file: normaliser: expected " + std::to_string(dim) + " values (descriptor x window)");
    }
    const auto& pj = json_io::field(j, "pca", "model");
    m.pca.mean = json_io::read_matrix<Eigen::VectorXf>(pj, "mean", "pca");
    m.pca.components = json_io::read_matrix<Eigen::MatrixXf>(pj, "components", "pca");
    m.pca.variances = json_io::read_matrix<Eigen::VectorXf>(pj, "variances", "pca");
    if (m.pca.enabled()) {
      if (m.pca.components.cols() != dim || m.pca.mean.size() != dim)
        throw InputError("model file: pca: expected components of dimension " + std::to_string(dim));
      m.pca.prepare();
    }
    m.classifier = classifier_from_json(json_io::field(j, "classifier", "model"));
    const int cdim = m.pca.enabled() ? m.pca.dims() : dim;
    if (m.classifier->dims() != cdim)
      throw InputError("model file: classifier: dimension " + std::to_string(m.classifier->dims()) + ", expected " +
                       std::to_string(cdim));
    if (const std::vector<int> blocks = m.classifier->blocks(); !blocks.empty() && (m.pca.enabled() || blocks != m.feature_blocks()))
      throw InputError("model file: classifier.blocks: expected the pooling's " + std::to_string(m.feature_blocks().size()) +
                       " blocks and no pca");
    if (m.classes.empty()) throw InputError("model file: classes: empty");
    m.timing = j.contains("timing") ? TimingPriors::from_json(j["timing"], int(m.classes.size()))
                                    : TimingPriors::fallback(int(m.classes.size()));
    return m;
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed model file (" + e.what() + ")");
  }
}

void ActionModel::check_fits(const RecognitionParams& params, const std::string& origin) const {
  std::ostringstream diff;
  diff << std::boolalpha;
  auto compare = [&](const char* section, const auto& model, const auto& config) {
    std::remove_cvref_t<decltype(model)>::fields([&](const char* key, auto member, const auto&...) {
      const auto &a = model.*member, &b = config.*member;
      if (a == b) return;
      diff << "\n  recognition." << section << "." << key << ": model ";
      if constexpr (NamedEnum<std::remove_cvref_t<decltype(a)>>) diff << enum_name(a) << ", config " << enum_name(b);
      else diff << a << ", config " << b;
    });
  };
  compare("descriptor", descriptor, params.descriptor);
  compare("window", feature_window(window), feature_window(params.window));
  const std::string s = diff.str();
  if (!s.empty())
    throw InputError(origin + ": the model does not fit the config (retrain it, or set these to the model's values):" + s);
}

}  // namespace actiond::recognition
