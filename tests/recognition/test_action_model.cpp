#include "actiond/core/error.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/random.hpp"

#include "test_support.hpp"
#include "thesis_setting.hpp"

#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>

using namespace actiond;
using namespace actiond::recognition;

namespace {

ActionModel small_model(ClassifierType type, Metric metric = Metric::euclidean) {
  ActionModel m;
  m.descriptor = test::thesis_descriptor();
  m.window = test::thesis_window();
  m.descriptor.nx = 2, m.descriptor.ny = 1, m.descriptor.nz = 2;  // 4 cells x 4 = 16 per frame
  m.window.length = 3;
  m.classifier_params.type = type;
  m.classifier_params.metric = metric;
  m.classifier_params.pca_variance = 0.99;
  m.classifier_params.pca_max_components = 8;
  m.classes = {"a", "b", "c"};
  SplitMix64 rng(2);
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (int i = 0; i < 60; ++i) {
    Eigen::VectorXf s(m.sequence_size());
    for (int k = 0; k < s.size(); ++k) s(k) = 0.1f * float(rng.normal()) + ((k % 3) == i % 3 ? 1.f : 0.f);
    seqs.push_back(s);
    labels.push_back(i % 3);
  }
  m.train(seqs, labels);
  return m;
}

}  // namespace

TEST_CASE("a model file round-trips: the loaded model predicts exactly as the saved one") {
  auto dir = test::scratch_dir("action_model");
  for (auto [type, metric] : std::vector<std::pair<ClassifierType, Metric>>{
           {ClassifierType::nn, Metric::euclidean}, {ClassifierType::knn, Metric::mahalanobis}, {ClassifierType::gmm, Metric::euclidean}}) {
    ActionModel m = small_model(type, metric);
    CHECK(m.sequence_size() == 48);
    auto path = (dir / (std::string(enum_name(type)) + ".model")).string();
    m.save(path);
    ActionModel back = ActionModel::load(path);
    CHECK(back.classes == m.classes);
    CHECK(back.descriptor == m.descriptor);
    CHECK(back.window == m.window);
    CHECK(back.classifier->kind() == m.classifier->kind());
    SplitMix64 rng(9);
    for (int i = 0; i < 20; ++i) {
      Eigen::VectorXf s(48);
      for (int k = 0; k < 48; ++k) s(k) = float(rng.normal()) + ((k % 3) == i % 3 ? 1.f : 0.f);
      Prediction a, b;
      m.predict(s, a);
      back.predict(s, b);
      CHECK(a.label == b.label);
      CHECK(a.confidence == doctest::Approx(b.confidence).epsilon(1e-4));
      CHECK(a.label == i % 3);
    }
  }
}

namespace {

// The model file as a JSON value (it is CBOR), and back.
nlohmann::json read_model_json(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return nlohmann::json::from_cbor(f);
}
void write_model_json(const std::string& path, const nlohmann::json& j) {
  const auto bytes = nlohmann::json::to_cbor(j);
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(bytes.data()),
                                                                std::streamsize(bytes.size()));
}

// Every float block of a model written as the JSON arrays of model files before CBOR.
void blocks_to_arrays(nlohmann::json& j) {
  if (j.is_binary()) {
    std::vector<double> v(j.get_binary().size() / sizeof(float));
    for (size_t i = 0; i < v.size(); ++i) {
      float f;
      std::memcpy(&f, j.get_binary().data() + i * sizeof(float), sizeof f);
      v[i] = f;
    }
    j = v;
  } else if (j.is_structured()) {
    for (auto& e : j) blocks_to_arrays(e);
  }
}

}  // namespace

TEST_CASE("every descriptor, window and classifier setting comes back from the model file") {
  // Each field away from its default (and from thesis_setting), so a field the loader forgets
  // (or reads under another name) comes back as its default and fails here.
  ActionModel m;
  DescriptorParams& d = m.descriptor;
  d.nx = 2, d.ny = 3, d.nz = 2;
  d.features = Features::kinematic;
  d.occupancy = true;
  d.occupancy_weight = 0.75;
  d.facing = Facing::cloud;
  d.min_points = 11;
  d.min_kinematic_points = 7;
  d.motion_threshold = 0.125;
  // turn_deg is not a model setting: a model's descriptor is the camera's view (params.hpp).
  WindowParams& w = m.window;
  w.length = 4;
  w.train_sampling = Sampling::mixed;
  w.mixed_span = 3;
  w.sliding_stride = 5;
  w.normalisation = Normalisation::l2;
  w.pooling = Pooling::pyramid;  // hog's settings below are saved and loaded all the same
  w.pyramid_levels = 2;
  w.hog_cells = 4;
  w.hog_bins = 5;
  w.hog_crop = HogCrop::box;
  w.pyramid_split = PyramidSplit::frames;
  w.hog_profile = true;
  ClassifierParams& c = m.classifier_params;
  c.type = ClassifierType::gmm;
  c.metric = Metric::mahalanobis;
  c.k = 3;
  c.pca_variance = 0.9;
  c.pca_max_components = 6;
  c.mahalanobis_shrinkage = 0.3;
  c.gmm_components = 1;
  c.gmm_covariance = Covariance::full;
  c.gmm_regularisation = 0.05;
  c.gmm_iterations = 7;
  c.seed = 9;
  c.crc_lambda = 0.02;
  c.svm_c = 2.5;
  c.svm_iterations = 30;
  c.kelm_c = 10;
  c.kelm_gamma = 0.5;
  c.kelm_kernel = KelmKernel::blocks;
  c.kelm_block_components = 8;
  c.augment_turn_deg = 10;
  c.test_turns = true;
  // Every setting in the field lists (params.hpp) is away from its default, so this test keeps up
  // with the lists.
  auto each_setting = [](const auto& a, const auto& b, auto check) {
    std::remove_cvref_t<decltype(a)>::fields([&](const char* key, auto member, const auto&...) {
      CAPTURE(key);
      check(a.*member == b.*member);
    });
  };
  each_setting(d, DescriptorParams{}, [](bool same) { CHECK_FALSE(same); });
  each_setting(w, WindowParams{}, [](bool same) { CHECK_FALSE(same); });
  each_setting(c, ClassifierParams{}, [](bool same) { CHECK_FALSE(same); });
  m.classes = {"a", "b"};
  SplitMix64 rng(3);
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (int i = 0; i < 40; ++i) {
    Eigen::VectorXf s(m.sequence_size());
    for (int k = 0; k < s.size(); ++k) s(k) = 0.1f * float(rng.normal()) + ((k % 2) == i % 2 ? 1.f : 0.f);
    seqs.push_back(s);
    labels.push_back(i % 2);
  }
  m.train(seqs, labels);
  const auto path = (test::scratch_dir("action_model") / "every_field.model").string();
  m.save(path);
  const ActionModel back = ActionModel::load(path);
  CHECK(back.descriptor == m.descriptor);
  CHECK(back.window == m.window);
  CHECK(back.classifier_params == m.classifier_params);
  // Each setting, for a message that names the one that is lost.
  each_setting(back.descriptor, d, [](bool same) { CHECK(same); });
  each_setting(back.window, w, [](bool same) { CHECK(same); });
  each_setting(back.classifier_params, c, [](bool same) { CHECK(same); });
}

TEST_CASE("loading a broken model file gives a clear error") {
  auto dir = test::scratch_dir("action_model_errors");
  auto path = (dir / "m.model").string();
  small_model(ClassifierType::nn).save(path);
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  const nlohmann::json j = read_model_json(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("not a model file (CBOR"), InputError);
  std::ofstream(path, std::ios::trunc) << "{\"format\": ";
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("not a model file (JSON"), InputError);
  nlohmann::json v7 = j;
  v7["version"] = 7;
  write_model_json(path, v7);
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("version 7"), InputError);
  nlohmann::json nx = j;
  nx["descriptor"]["nx"] = 3;  // the descriptor no longer matches the arrays
  write_model_json(path, nx);
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("normaliser"), InputError);
  // The same ranges and names as the config (the field lists of params.hpp).
  nlohmann::json big = j;
  big["descriptor"]["nx"] = 200;
  write_model_json(path, big);
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("descriptor.nx: 200 is out of range [1, 96]"), InputError);
  nlohmann::json pooling = j;
  pooling["window"]["pooling"] = "hogg";
  write_model_json(path, pooling);
  CHECK_THROWS_WITH_AS(ActionModel::load(path),
                       doctest::Contains("window.pooling: 'hogg' is not one of concat, pyramid, hog"), InputError);
  nlohmann::json gone = j;
  gone["window"].erase("length");
  write_model_json(path, gone);
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("window: missing field \"length\""), InputError);
  nlohmann::json odd = j;
  odd["pca"]["mean"]["data"].get_binary().pop_back();  // not a whole number of floats
  write_model_json(path, odd);
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("pca.mean"), InputError);
  CHECK_THROWS_WITH_AS(ActionModel::load((dir / "absent.model").string()), doctest::Contains("cannot open"), InputError);
}

TEST_CASE("a JSON model file (the format before CBOR) still loads and predicts as the CBOR one") {
  auto dir = test::scratch_dir("action_model_json");
  const auto cbor = (dir / "m.model").string(), text = (dir / "old.model").string();
  ActionModel m = small_model(ClassifierType::nn);
  m.save(cbor);
  nlohmann::json j = read_model_json(cbor);
  blocks_to_arrays(j);
  std::ofstream(text) << j.dump() << "\n";
  ActionModel a = ActionModel::load(cbor), b = ActionModel::load(text);
  CHECK(b.classes == a.classes);
  CHECK(b.sequence_size() == a.sequence_size());
  Prediction pa, pb;
  for (int i = 0; i < 6; ++i) {
    const Eigen::VectorXf s = Eigen::VectorXf::Constant(a.sequence_size(), 0.1f * float(i));
    a.predict(s, pa), b.predict(s, pb);
    CHECK(pa.label == pb.label);
    CHECK(pa.confidence == doctest::Approx(pb.confidence).epsilon(1e-6));
  }
}

TEST_CASE("a model that does not fit the config is refused, naming each key") {
  ActionModel m = small_model(ClassifierType::nn);
  RecognitionParams p;
  p.descriptor = m.descriptor;
  p.window = m.window;
  CHECK_NOTHROW(m.check_fits(p, "m.model"));
  p.window.train_sampling = Sampling::uniform;  // training-only: not compared
  CHECK_NOTHROW(m.check_fits(p, "m.model"));
  p.descriptor.nx = 5;
  p.window.length = 10;
  CHECK_THROWS_WITH_AS(m.check_fits(p, "m.model"),
                       doctest::Contains("recognition.descriptor.nx: model 2, config 5"), InputError);
  CHECK_THROWS_WITH_AS(m.check_fits(p, "m.model"), doctest::Contains("recognition.window.length: model 3, config 10"),
                       InputError);
}

TEST_CASE("test_turns: the model records it, and a prediction over views is the mean of the views' scores") {
  ActionModel m = small_model(ClassifierType::knn);
  m.classifier_params.augment_turn_deg = 15, m.classifier_params.test_turns = true;
  auto path = (test::scratch_dir("action_model") / "turns.model").string();
  m.save(path);
  CHECK(ActionModel::load(path).classifier_params.test_turns);
  SplitMix64 rng(4);
  std::vector<Eigen::VectorXf> views;
  for (int v = 0; v < 3; ++v) {
    views.emplace_back(48);
    for (int k = 0; k < 48; ++k) views.back()(k) = float(rng.normal()) + ((k % 3) == v ? 1.f : 0.f);
  }
  Eigen::VectorXf mean = Eigen::VectorXf::Zero(3);
  Prediction p;
  for (const auto& v : views) m.predict(v, p), mean += p.scores / 3.f;
  Prediction all;
  m.predict(std::span<const Eigen::VectorXf>(views), all);
  CHECK((all.scores - mean).norm() < 1e-5f);
  Eigen::Index best;
  CHECK(all.confidence == doctest::Approx(mean.maxCoeff(&best)));
  CHECK(all.label == int(best));
  // One view is the plain prediction.
  m.predict(std::span<const Eigen::VectorXf>(views.data(), 1), all);
  m.predict(views[0], p);
  CHECK(all.label == p.label);
  CHECK((all.scores - p.scores).norm() < 1e-6f);
}

TEST_CASE("a batch of windows (the tracks of a frame, each from several views) predicts as each window alone") {
  for (ClassifierType type : {ClassifierType::kelm, ClassifierType::knn}) {
    ActionModel m = small_model(type);
    SplitMix64 rng(4);
    std::vector<Eigen::VectorXf> seqs;
    for (int i = 0; i < 10; ++i) {
      Eigen::VectorXf s(m.sequence_size());
      for (int k = 0; k < s.size(); ++k) s(k) = float(rng.normal()) + ((k % 3) == i % 3 ? 1.f : 0.f);
      seqs.push_back(s);
    }
    // Five windows of two views each, in one call.
    std::vector<const Eigen::VectorXf*> ptrs;
    for (const auto& s : seqs) ptrs.push_back(&s);
    std::vector<Prediction> batch(5);
    m.predict(ptrs, 2, batch);
    for (int b = 0; b < 5; ++b) {
      Prediction alone;
      m.predict(std::span<const Eigen::VectorXf>(seqs.data() + 2 * b, 2), alone);
      CHECK(batch[size_t(b)].label == alone.label);
      CHECK(batch[size_t(b)].confidence == doctest::Approx(alone.confidence).epsilon(1e-5));
      CHECK((batch[size_t(b)].scores - alone.scores).norm() < 1e-5f);
      Prediction a, c;  // and a window of one view is the single-sequence prediction
      m.predict(seqs[size_t(2 * b)], a);
      m.predict(std::span<const Eigen::VectorXf>(seqs.data() + 2 * b, 1), c);
      CHECK(a.label == c.label);
      CHECK((a.scores - c.scores).norm() < 1e-5f);
    }
  }
}
