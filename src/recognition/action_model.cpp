#include "actiond/recognition/action_model.hpp"

#include "actiond/core/error.hpp"
#include "actiond/recognition/motion_map_hog.hpp"
#include "actiond/recognition/temporal_pyramid.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"
#include "json_matrix.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace actiond::recognition {

namespace {

nlohmann::json descriptor_json(const DescriptorParams& d) {
  return {{"nx", d.nx},
          {"ny", d.ny},
          {"nz", d.nz},
          {"features", json_io::name(d.features)},
          {"occupancy", d.occupancy},
          {"occupancy_weight", d.occupancy_weight},
          {"facing", json_io::name(d.facing)},
          {"min_points", d.min_points},
          {"min_kinematic_points", d.min_kinematic_points},
          {"motion_threshold", d.motion_threshold}};
}

nlohmann::json window_json(const WindowParams& w) {
  return {{"length", w.length},
          {"train_sampling", json_io::name(w.train_sampling)},
          {"mixed_span", w.mixed_span},
          {"sliding_stride", w.sliding_stride},
          {"normalisation", json_io::name(w.normalisation)},
          {"pooling", json_io::name(w.pooling)},
          {"pyramid_levels", w.pyramid_levels},
          {"hog_cells", w.hog_cells},
          {"hog_bins", w.hog_bins},
          {"hog_crop", json_io::name(w.hog_crop)},
          {"pyramid_split", json_io::name(w.pyramid_split)},
          {"hog_profile", w.hog_profile}};
}

nlohmann::json classifier_params_json(const ClassifierParams& c) {
  return {{"type", json_io::name(c.type)},
          {"metric", json_io::name(c.metric)},
          {"k", c.k},
          {"pca_variance", c.pca_variance},
          {"pca_max_components", c.pca_max_components},
          {"mahalanobis_shrinkage", c.mahalanobis_shrinkage},
          {"gmm_components", c.gmm_components},
          {"gmm_covariance", json_io::name(c.gmm_covariance)},
          {"gmm_regularisation", c.gmm_regularisation},
          {"gmm_iterations", c.gmm_iterations},
          {"seed", c.seed},
          {"crc_lambda", c.crc_lambda},
          {"svm_c", c.svm_c},
          {"svm_iterations", c.svm_iterations},
          {"kelm_c", c.kelm_c},
          {"kelm_gamma", c.kelm_gamma},
          {"kelm_kernel", json_io::name(c.kelm_kernel)},
          {"kelm_block_components", c.kelm_block_components},
          {"augment_turn_deg", c.augment_turn_deg},
          {"test_turns", c.test_turns}};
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
  j["descriptor"] = descriptor_json(descriptor);
  j["window"] = window_json(window);
  j["classifier_params"] = classifier_params_json(classifier_params);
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
    const auto& d = json_io::field(j, "descriptor", "model");
    m.descriptor.nx = get<int>(d, "nx", "descriptor");
    m.descriptor.ny = get<int>(d, "ny", "descriptor");
    m.descriptor.nz = get<int>(d, "nz", "descriptor");
    m.descriptor.features = get<Features>(d, "features", "descriptor");
    m.descriptor.occupancy = get<bool>(d, "occupancy", "descriptor");
    m.descriptor.occupancy_weight = get<double>(d, "occupancy_weight", "descriptor");
    m.descriptor.facing = get<Facing>(d, "facing", "descriptor");
    m.descriptor.min_points = get<int>(d, "min_points", "descriptor");
    m.descriptor.min_kinematic_points = get<int>(d, "min_kinematic_points", "descriptor");
    // Models written before the motion threshold existed had none.
    m.descriptor.motion_threshold = d.value("motion_threshold", 0.0);
    {
      // dmm has three maps of the grid's faces, not a grid of cells: its limit is on the maps.
      const auto& g = m.descriptor;
      const long cells = g.features == Features::dmm ? long(g.nx) * g.nz + long(g.ny) * g.nz + long(g.nx) * g.ny
                                             : long(g.nx) * g.ny * g.nz;
      if (g.nx < 1 || g.ny < 1 || g.nz < 1 || g.nx > 4096 || g.ny > 4096 || g.nz > 4096 ||
          cells > (g.features == Features::dmm ? 16384 : 4096))
        throw InputError("model file: descriptor: grid size out of range");
    }
    const auto& w = json_io::field(j, "window", "model");
    m.window.length = get<int>(w, "length", "window");
    m.window.train_sampling = get<Sampling>(w, "train_sampling", "window");
    m.window.mixed_span = get<int>(w, "mixed_span", "window");
    m.window.sliding_stride = get<int>(w, "sliding_stride", "window");
    m.window.normalisation = get<Normalisation>(w, "normalisation", "window");
    // Models written before temporal pooling existed concatenate (the thesis window).
    m.window.pooling = w.contains("pooling") ? get<Pooling>(w, "pooling", "window") : Pooling::concat;
    m.window.pyramid_levels = w.value("pyramid_levels", m.window.pyramid_levels);
    m.window.hog_cells = w.value("hog_cells", m.window.hog_cells);
    m.window.hog_bins = w.value("hog_bins", m.window.hog_bins);
    if (w.contains("hog_crop")) m.window.hog_crop = get<HogCrop>(w, "hog_crop", "window");
    m.window.pyramid_split = w.contains("pyramid_split") ? get<PyramidSplit>(w, "pyramid_split", "window") : PyramidSplit::frames;
    m.window.hog_profile = w.value("hog_profile", false);  // absent before the profile
    if (m.window.pooling == Pooling::hog && m.descriptor.features != Features::dmm)
      throw InputError("model file: window.pooling hog needs descriptor.features dmm");
    if (m.window.hog_cells < 1 || m.window.hog_cells > 64 || m.window.hog_bins < 0 || m.window.hog_bins > 36)
      throw InputError("model file: window.hog_cells or hog_bins out of range");
    if (m.window.pyramid_levels < 1 || m.window.pyramid_levels > 6)
      throw InputError("model file: window.pyramid_levels out of range");
    if (m.window.length < 1 || m.window.length > 1000) throw InputError("model file: window.length out of range");
    if (j.contains("classifier_params")) {
      const auto& c = j["classifier_params"];
      if (c.contains("type")) m.classifier_params.type = get<ClassifierType>(c, "type", "classifier_params");
      if (c.contains("metric")) m.classifier_params.metric = get<Metric>(c, "metric", "classifier_params");
      m.classifier_params.k = c.value("k", m.classifier_params.k);
      m.classifier_params.pca_variance = c.value("pca_variance", m.classifier_params.pca_variance);
      m.classifier_params.pca_max_components = c.value("pca_max_components", m.classifier_params.pca_max_components);
      m.classifier_params.mahalanobis_shrinkage = c.value("mahalanobis_shrinkage", m.classifier_params.mahalanobis_shrinkage);
      m.classifier_params.gmm_components = c.value("gmm_components", m.classifier_params.gmm_components);
      if (c.contains("gmm_covariance")) m.classifier_params.gmm_covariance = get<Covariance>(c, "gmm_covariance", "classifier_params");
      m.classifier_params.gmm_regularisation = c.value("gmm_regularisation", m.classifier_params.gmm_regularisation);
      m.classifier_params.gmm_iterations = c.value("gmm_iterations", m.classifier_params.gmm_iterations);
      m.classifier_params.seed = c.value("seed", m.classifier_params.seed);
      m.classifier_params.crc_lambda = c.value("crc_lambda", m.classifier_params.crc_lambda);
      m.classifier_params.svm_c = c.value("svm_c", m.classifier_params.svm_c);
      m.classifier_params.svm_iterations = c.value("svm_iterations", m.classifier_params.svm_iterations);
      m.classifier_params.kelm_c = c.value("kelm_c", m.classifier_params.kelm_c);
      m.classifier_params.kelm_gamma = c.value("kelm_gamma", m.classifier_params.kelm_gamma);
      if (c.contains("kelm_kernel")) m.classifier_params.kelm_kernel = get<KelmKernel>(c, "kelm_kernel", "classifier_params");
      m.classifier_params.kelm_block_components = c.value("kelm_block_components", m.classifier_params.kelm_block_components);
      m.classifier_params.augment_turn_deg = c.value("augment_turn_deg", 0.0);
      m.classifier_params.test_turns = c.value("test_turns", false);  // absent before test_turns
    }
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
  auto text = [](const auto& v) {
    if constexpr (NamedEnum<std::decay_t<decltype(v)>>) return enum_name(v);
    else return v;
  };
  auto cmp = [&](const std::string& key, const auto& model_value, const auto& config_value) {
    if (!(model_value == config_value))
      diff << "\n  recognition." << key << ": model " << text(model_value) << ", config " << text(config_value);
  };
  const auto& d = params.descriptor;
  cmp("descriptor.nx", descriptor.nx, d.nx);
  cmp("descriptor.ny", descriptor.ny, d.ny);
  cmp("descriptor.nz", descriptor.nz, d.nz);
  cmp("descriptor.features", descriptor.features, d.features);
  cmp("descriptor.occupancy", descriptor.occupancy, d.occupancy);
  cmp("descriptor.occupancy_weight", descriptor.occupancy_weight, d.occupancy_weight);
  cmp("descriptor.facing", descriptor.facing, d.facing);
  cmp("descriptor.min_points", descriptor.min_points, d.min_points);
  cmp("descriptor.min_kinematic_points", descriptor.min_kinematic_points, d.min_kinematic_points);
  cmp("descriptor.motion_threshold", descriptor.motion_threshold, d.motion_threshold);
  cmp("window.length", window.length, params.window.length);
  cmp("window.normalisation", window.normalisation, params.window.normalisation);
  cmp("window.pooling", window.pooling, params.window.pooling);
  if (window.pooling != Pooling::concat) cmp("window.pyramid_levels", window.pyramid_levels, params.window.pyramid_levels);
  if (window.pooling == Pooling::hog) {
    cmp("window.hog_cells", window.hog_cells, params.window.hog_cells);
    cmp("window.hog_bins", window.hog_bins, params.window.hog_bins);
    cmp("window.hog_crop", window.hog_crop, params.window.hog_crop);
    cmp("window.pyramid_split", window.pyramid_split, params.window.pyramid_split);
    cmp("window.hog_profile", window.hog_profile, params.window.hog_profile);
  }
  const std::string s = diff.str();
  if (!s.empty())
    throw InputError(origin + ": the model does not fit the config (retrain it, or set these to the model's values):" + s);
}

}  // namespace actiond::recognition
