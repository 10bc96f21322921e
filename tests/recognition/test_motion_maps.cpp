// Depth motion maps, the temporal pyramid and the collaborative-representation classifier.
#include "actiond/core/error.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/recognition/collaborative_representation.hpp"
#include "actiond/recognition/random.hpp"
#include "actiond/recognition/temporal_pyramid.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"

#include "recognition/synthetic_flow.hpp"
#include "recognition/synthetic_model.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

using namespace actiond;
using namespace actiond::recognition;

namespace {

DescriptorParams dmm_params(bool occupancy) {
  DescriptorParams p;
  p.features = Features::dmm, p.nx = 12, p.ny = 8, p.nz = 16, p.facing = Facing::none, p.occupancy = occupancy;
  return p;
}

float sum(const Eigen::VectorXf& v, int first, int count) { return v.segment(first, count).sum(); }

}  // namespace

TEST_CASE("dmm: three maps per frame, zero motion on the first frame and for a still person") {
  VoxelDescriptor d(dmm_params(true));
  CHECK(d.size() == 2 * (12 * 16 + 8 * 16 + 12 * 8));
  test::PersonPose pose;
  Eigen::VectorXf a, b;
  REQUIRE(d.compute(test::make_person(pose, 1), a));
  CHECK(sum(a, 0, 416) == 0.f);  // no previous frame
  CHECK(sum(a, 416, 416) > 0.f);  // the maps themselves (occupancy on)
  REQUIRE(d.compute(test::make_person(pose, 1), b));
  CHECK(sum(b, 0, 416) == 0.f);   // the same cloud again: nothing moved
  CHECK(sum(b, 416, 416) == doctest::Approx(sum(a, 416, 416)));
}

TEST_CASE("dmm: a waving arm moves cells at arm height, not at the legs") {
  VoxelDescriptor d(dmm_params(false));
  CHECK(d.size() == 416);
  test::PersonPose pose;
  pose.motion = test::Motion::wave, pose.points = 4000;
  Eigen::VectorXf f;
  pose.phase = 0.f;
  REQUIRE(d.compute(test::make_person(pose, 3), f));
  pose.phase = 0.3f;  // the arm turned by 0.9 rad
  REQUIRE(d.compute(test::make_person(pose, 3), f));
  // Front map rows (nz = 16 over 2.4 m around the median height): the legs are the lowest rows.
  float legs = 0, upper = 0;
  for (int iz = 0; iz < 16; ++iz)
    for (int ix = 0; ix < 12; ++ix) (iz < 6 ? legs : upper) += f(iz * 12 + ix);
  CHECK(upper > 0.5f);
  // The legs do not move, but the box's median centre shifts a little with the arm, so a few
  // leg cells near a cell border change too.
  CHECK(legs < 0.5f * upper);
}

TEST_CASE("temporal pyramid: level means over the whole window, its halves and quarters") {
  WindowParams w;
  w.length = 8, w.pooling = Pooling::pyramid, w.pyramid_levels = 3;
  CHECK(pooled_size(w, 2) == 14);
  Eigen::VectorXf seq(16), out;
  for (int f = 0; f < 8; ++f) seq(2 * f) = float(f), seq(2 * f + 1) = 1.f;
  pool_sequence(w, 2, seq, out);
  REQUIRE(out.size() == 14);
  CHECK(out(0) == doctest::Approx(3.5f));
  CHECK(out(1) == doctest::Approx(1.f));
  CHECK(out(2) == doctest::Approx(1.5f));  // frames 0-3
  CHECK(out(4) == doctest::Approx(5.5f));  // frames 4-7
  CHECK(out(6) == doctest::Approx(0.5f));  // frames 0-1
  CHECK(out(12) == doctest::Approx(6.5f));  // frames 6-7
  w.length = 3;  // more parts than frames at level 2: every part still has a frame
  Eigen::VectorXf s3(6);
  s3 << 0, 0, 3, 3, 6, 6;
  pool_sequence(w, 2, s3, out);
  CHECK(out.allFinite());
  CHECK(out(0) == doctest::Approx(3.f));
  w.pooling = Pooling::concat;
  CHECK(pooled_size(w, 2) == 6);
  pool_sequence(w, 2, s3, out);
  CHECK(out == s3);
}

TEST_CASE("crc: codes a query over all classes and picks the best reconstructing one; it round-trips") {
  // Each class spans a 2-D subspace of its own; queries are new combinations within it, which no
  // single training sample matches (what nearest neighbours need), but the class's samples span.
  SplitMix64 rng(4);
  const int d = 12, classes = 4;
  auto sample = [&](int c) {
    Eigen::VectorXf x = 0.02f * Eigen::VectorXf::NullaryExpr(d, [&] { return float(rng.normal()); });
    const float a = float(rng.uniform()), b = float(rng.uniform());
    x(3 * c) += a, x(3 * c + 1) += b, x(3 * c + 2) += 0.5f;
    return x;
  };
  Eigen::MatrixXf X(classes * 15, d);
  std::vector<int> y;
  for (int i = 0; i < X.rows(); ++i) X.row(i) = sample(i % classes).transpose(), y.push_back(i % classes);
  CollaborativeRepresentationClassifier crc(0.01);
  crc.fit(X, y, classes);
  CHECK(crc.dims() == d);
  nlohmann::json j;
  crc.to_json(j);
  CollaborativeRepresentationClassifier back;
  back.from_json(j);
  int ok = 0;
  Prediction p, q;
  for (int i = 0; i < 40; ++i) {
    const Eigen::VectorXf x = sample(i % classes);
    crc.predict(x, p);
    back.predict(x, q);
    ok += p.label == i % classes;
    CHECK(p.scores.sum() == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(p.confidence == doctest::Approx(p.scores.maxCoeff()));
    CHECK(q.label == p.label);
    CHECK(q.confidence == doctest::Approx(p.confidence).epsilon(1e-4));
  }
  CHECK(ok == 40);
  // More dimensions than samples: the n x n form of the same solve.
  Eigen::MatrixXf wide = Eigen::MatrixXf::Zero(X.rows(), 200);
  wide.leftCols(d) = X;
  CollaborativeRepresentationClassifier crc2(0.01);
  crc2.fit(wide, y, classes);
  Eigen::VectorXf x = Eigen::VectorXf::Zero(200);
  x.head(d) = sample(2);
  crc2.predict(x, p);
  CHECK(p.label == 2);
}

TEST_CASE("a pyramid-pooled dmm model with crc round-trips and checks pooling against the config") {
  auto dir = test::scratch_dir("motion_maps");
  ActionModel m;
  m.descriptor = dmm_params(false);
  m.descriptor.nx = 2, m.descriptor.ny = 2, m.descriptor.nz = 2;  // 4 + 4 + 4 = 12 per frame
  m.window.length = 6, m.window.pooling = Pooling::pyramid, m.window.pyramid_levels = 2;
  m.classifier_params.type = ClassifierType::crc;
  m.classifier_params.pca_variance = 0.99;
  m.classes = {"a", "b"};
  CHECK(m.sequence_size() == 72);
  CHECK(m.feature_size() == 36);
  SplitMix64 rng(5);
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> labels;
  for (int i = 0; i < 40; ++i) {
    Eigen::VectorXf s = Eigen::VectorXf::NullaryExpr(72, [&] { return 0.1f * float(rng.normal()); });
    for (int f = 0; f < 6; ++f) s(f * 12 + (i % 2 ? 1 : 7)) += 1.f;
    seqs.push_back(s), labels.push_back(i % 2);
  }
  m.train(seqs, labels);
  const auto path = (dir / "dmm.model").string();
  m.save(path);
  ActionModel back = ActionModel::load(path);
  CHECK(back.window == m.window);
  CHECK(back.classifier->kind() == "crc");
  Prediction a, b;
  for (size_t i = 0; i < 6; ++i) {
    m.predict(seqs[i], a), back.predict(seqs[i], b);
    CHECK(a.label == labels[i]);
    CHECK(b.label == a.label);
  }
  RecognitionParams p;
  p.descriptor = m.descriptor, p.window = m.window;
  CHECK_NOTHROW(m.check_fits(p, "dmm.model"));
  p.window.pooling = Pooling::concat;
  CHECK_THROWS_WITH_AS(m.check_fits(p, "dmm.model"), doctest::Contains("recognition.window.pooling: model pyramid, config concat"),
                       InputError);
}

TEST_CASE("the recogniser runs a dmm model with pyramid pooling on its rolling window (nothing else to change)") {
  RecognitionParams params;
  params.descriptor = dmm_params(true);
  params.window.length = 20, params.window.pooling = Pooling::pyramid;
  params.classifier.type = ClassifierType::crc;
  params.segmenter.fusion = Fusion::off;
  // 3 actors x still and wave (the shared trainer, facing and noise as PersonPose's defaults).
  test::SyntheticModelSpec spec;
  spec.classes = {"standing", "hand_waving"};
  spec.actors = 3, spec.frames = 60, spec.points = 1500, spec.yaw_step = 0, spec.phase_step = 0.2f;
  spec.yaw0 = test::PersonPose{}.yaw, spec.noise = test::PersonPose{}.noise;
  auto model = test::synthetic_model(params, spec);
  ActionRecognizer rec(params, model);
  std::vector<ActionEvent> events;
  int waving = 0, predicted = 0;
  for (int f = 0; f < 60; ++f) {
    test::PersonPose pose;
    pose.motion = test::Motion::wave, pose.phase = float(f) / 30.f + 0.5f, pose.points = 1500;
    auto cloud = test::make_person(pose, uint64_t(7000 + f));
    rec.update(f / 30.0, {{1, {0, 0, 0.9f}, {0.6f, 0.3f, 1.75f}, &cloud}}, events);
    const TrackStatus* st = rec.status_of(1);
    REQUIRE(st);
    if (!st->classifier_label.empty()) ++predicted, waving += st->classifier_label == "hand_waving";
  }
  CHECK(predicted >= 60 - params.window.length);
  CHECK(waving >= predicted * 9 / 10);
}
