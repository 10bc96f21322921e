// DMM-HOG window pooling (motion_map_hog.hpp), the motion threshold and the linear SVM.
#include "actiond/core/error.hpp"
#include "actiond/recognition/action_model.hpp"
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/recognition/linear_svm.hpp"
#include "actiond/recognition/motion_map_hog.hpp"
#include "actiond/recognition/random.hpp"
#include "actiond/recognition/sequence_window.hpp"
#include "actiond/recognition/voxel_descriptor.hpp"

#include "recognition/synthetic_flow.hpp"
#include "recognition/synthetic_model.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>

using namespace actiond;
using namespace actiond::recognition;

namespace {

// Front 8 x 10, side 4 x 10, top 8 x 4: 80 + 40 + 32 = 152 values per frame.
DescriptorParams small_dmm() {
  DescriptorParams p;
  p.features = Features::dmm, p.nx = 8, p.ny = 4, p.nz = 10, p.facing = Facing::none, p.occupancy = false;
  return p;
}

WindowParams hog_window(int length, int cells, int bins, HogCrop crop = HogCrop::motion) {
  WindowParams w;
  w.length = length, w.pooling = Pooling::hog, w.pyramid_levels = 1, w.hog_cells = cells, w.hog_bins = bins, w.hog_crop = crop;
  w.pyramid_split = PyramidSplit::frames;
  return w;
}

// A window whose front map has motion in the cells [x0, x0 + w) x [y0, y0 + h) on every frame.
Eigen::VectorXf front_patch(int length, int x0, int y0, int w, int h) {
  Eigen::VectorXf seq = Eigen::VectorXf::Zero(length * 152);
  for (int f = 0; f < length; ++f)
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) seq(f * 152 + y * 8 + x) = 0.5f;
  return seq;
}

// 3 actors x still and wave (the shared trainer, facing and noise as PersonPose's defaults).
test::SyntheticModelSpec still_and_wave(int frames) {
  test::SyntheticModelSpec spec;
  spec.classes = {"standing", "hand_waving"};
  spec.actors = 3, spec.frames = frames, spec.points = 1500, spec.yaw_step = 0, spec.phase_step = 0.2f;
  spec.yaw0 = test::PersonPose{}.yaw, spec.noise = test::PersonPose{}.noise;
  return spec;
}

}  // namespace

TEST_CASE("dmm-hog: size, normalised maps, and the crop makes it invariant to where the motion is") {
  MotionMapHog hog(small_dmm(), hog_window(5, 2, 4));
  CHECK(hog.size() == 3 * 2 * 2 * 4);
  Eigen::VectorXf a, b;
  hog.pool(front_patch(5, 1, 2, 3, 4), a);
  hog.pool(front_patch(5, 4, 5, 3, 4), b);  // the same patch elsewhere in the box
  REQUIRE(a.size() == 48);
  // Square roots of a unit-length histogram: the fourth powers sum to 1.
  CHECK(a.head(16).array().square().square().sum() == doctest::Approx(1.f));
  CHECK(a.tail(32).norm() == 0.f);  // no motion in the side and top maps
  CHECK((a - b).norm() < 1e-5f);
  // Without the crop the cells see the patch at another place.
  MotionMapHog box(small_dmm(), hog_window(5, 2, 4, HogCrop::box));
  box.pool(front_patch(5, 1, 2, 3, 4), a);
  box.pool(front_patch(5, 4, 5, 3, 4), b);
  CHECK((a - b).norm() > 0.1f);
}

TEST_CASE("dmm-hog: a vertical edge votes for the horizontal gradient; bins 0 keeps the cells' means") {
  // Motion on the left half of the front map only: the gradient at the edge is along x.
  WindowParams w = hog_window(2, 1, 4, HogCrop::box);
  MotionMapHog hog(small_dmm(), w);
  Eigen::VectorXf seq = front_patch(2, 0, 0, 4, 10), out;
  hog.pool(seq, out);
  // One cell, 4 bins centred at 22.5, 67.5, 112.5 and 157.5 degrees: angle 0 (and 180) splits
  // between the first and the last; nothing in the vertical bins.
  CHECK(out(0) == doctest::Approx(out(3)));
  CHECK(out(0) > 0.5f);
  CHECK(out(1) == 0.f);
  CHECK(out(2) == 0.f);
  w.hog_bins = 0, w.hog_cells = 2;
  MotionMapHog means(small_dmm(), w);
  means.pool(seq, out);
  REQUIRE(out.size() == 3 * 4);
  // Front cells (2 x 2): left column 2 x 0.5 (summed over 2 frames) on every cell, right column 0.
  CHECK(out(0) == doctest::Approx(out(2)));
  CHECK(out(1) == 0.f);
  CHECK(out(0) == doctest::Approx(std::sqrt(1 / std::sqrt(2.f))));  // unit length, then the square root
}

TEST_CASE("dmm-hog: each part describes the sum of its own frames, whether or not its halves share them") {
  // Levels 0-2 (7 parts of 3 maps of 2 x 2 cells x 4 bins). A part's sum is taken from its two
  // halves on the next level when they cover exactly its frames, else from the frames.
  WindowParams w = hog_window(4, 2, 4);
  w.pyramid_levels = 3;
  const int per_part = 3 * 2 * 2 * 4;
  auto part = [&](const Eigen::VectorXf& v, int k) { return v.segment(k * per_part, per_part); };
  Eigen::VectorXf seq = front_patch(4, 1, 2, 3, 4), out;
  // A second shape on frame 1 only, so that frames 0 and 1 differ.
  for (int y = 5; y < 9; ++y) seq(152 + y * 8 + 6) = 0.9f;
  seq.segment(2 * 152, 2 * 152).setZero();  // frames 2 and 3: no motion
  MotionMapHog hog(small_dmm(), w);
  hog.pool(seq, out);
  // 4 frames nest: the window [0, 4) is its first half [0, 2) (the second half is still), which
  // is not its first quarter [0, 1).
  CHECK((part(out, 0) - part(out, 1)).norm() < 1e-6f);
  CHECK((part(out, 1) - part(out, 3)).norm() > 0.1f);
  CHECK(part(out, 2).norm() == 0.f);
  // 3 frames do not nest: the first half and the first two quarters are all frame 0, the second
  // half is frames 1 and 2 (still), the third quarter frame 1, the last frame 2.
  w.length = 3;
  MotionMapHog three(small_dmm(), w);
  three.pool(Eigen::VectorXf(seq.head(3 * 152)), out);
  CHECK((part(out, 1) - part(out, 3)).norm() < 1e-6f);
  CHECK((part(out, 3) - part(out, 4)).norm() < 1e-6f);
  CHECK((part(out, 1) - part(out, 5)).norm() > 0.1f);
  CHECK(part(out, 6).norm() == 0.f);
  CHECK((part(out, 2) - part(out, 5)).norm() < 1e-6f);
}

TEST_CASE("dmm-hog: an orientation's vote is split between its two bins with non-negative weights") {
  for (const int bins : {4, 8, 9}) {
    for (int n = 0; n < bins; ++n) {
      // Just below, at and just above each bin centre (and the ends of the range): the float sums
      // of a rounded floor would give a weight below 0 just below an integer.
      for (const float pos : {std::nextafter(float(n), -1.f), float(n), std::nextafter(float(n), 99.f), float(n) + 0.5f,
                              -0.5f, float(bins) - 0.5f}) {
        CAPTURE(bins);
        CAPTURE(pos);
        const OrientationVote v = split_orientation(pos, bins);
        CHECK(v.t >= 0.f);
        CHECK(v.t <= 1.f);  // 1 just below 0: all of the vote to bin 0
        CHECK(v.b0 >= 0);
        CHECK(v.b0 < bins);
        CHECK(v.b1 == (v.b0 + 1) % bins);
        // The vote's mean position is pos (around the circle).
        const float mean = float(v.b0) + v.t;
        CHECK(std::fmod(mean - pos + float(bins), float(bins)) == doctest::Approx(0.f).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("dmm-hog: an energy split gives a level's parts equal shares of the motion, whatever the pauses") {
  // A patch that moves on frames 8-11 only of a 12-frame window, and the same motion on frames
  // 0-3 of another: by frame counts the halves differ, by motion they are the same.
  auto late = [](int first) {
    Eigen::VectorXf seq = Eigen::VectorXf::Zero(12 * 152);
    for (int f = first; f < first + 4; ++f)
      for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 8; ++x)
          if (f - first < 2 ? x < 4 : y < 5) seq(f * 152 + y * 8 + x) = 0.5f;  // left half first, then the bottom
    return seq;
  };
  WindowParams w = hog_window(12, 2, 4, HogCrop::box);
  w.pyramid_levels = 2;
  MotionMapHog frames(small_dmm(), w);
  w.pyramid_split = PyramidSplit::energy;
  MotionMapHog energy(small_dmm(), w);
  Eigen::VectorXf a, b, c, d;
  frames.pool(late(8), a), frames.pool(late(0), b);
  energy.pool(late(8), c), energy.pool(late(0), d);
  REQUIRE(c.size() == 3 * 3 * 16);
  CHECK((a - b).norm() > 0.5f);   // the halves by frame counts: one empty, one with all the motion
  CHECK((c - d).norm() < 1e-5f);  // by motion: the left half in the first part, the right in the second
  CHECK((c.segment(48, 16) - c.segment(96, 16)).norm() > 0.1f);
  // A window without motion falls back to frame counts (and gives zeros, not NaN).
  energy.pool(Eigen::VectorXf::Zero(12 * 152), c);
  CHECK(c.norm() == 0.f);
}

TEST_CASE("dmm-hog: the motion profile holds each part's view shares and frame share; blocks cover the vector") {
  // Front motion on frames 0-5, the same amount of side motion on frames 6-11.
  Eigen::VectorXf seq = Eigen::VectorXf::Zero(12 * 152);
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 10; ++k) seq(f * 152 + (f < 6 ? 0 : 80) + 2 * k) = 0.5f;
  WindowParams w = hog_window(12, 2, 4, HogCrop::box);
  w.pyramid_levels = 2;
  MotionMapHog plain(small_dmm(), w);
  w.hog_profile = true;
  MotionMapHog hog(small_dmm(), w);
  CHECK(hog.size() == 3 * 3 * 16 + 3 * 4);
  const std::vector<int> blocks = hog.blocks();
  CHECK(blocks.size() == 10);
  CHECK(blocks.back() == 12);
  CHECK(std::accumulate(blocks.begin(), blocks.end(), 0) == hog.size());
  Eigen::VectorXf a, b;
  hog.pool(seq, a), plain.pool(seq, b);
  CHECK((a.head(b.size()) - b).norm() == 0.f);  // the histograms are the same
  const Eigen::VectorXf profile = a.tail(12);   // per part: front, side, top share, frame share
  const float expected[12] = {0.5f, 0.5f, 0.f, 1.f, 1.f, 0.f, 0.f, 0.5f, 0.f, 1.f, 0.f, 0.5f};
  for (int i = 0; i < 12; ++i) CHECK(profile(i) == doctest::Approx(expected[i]));
  hog.pool(Eigen::VectorXf::Zero(12 * 152), a);  // no motion: shares 0, not NaN
  CHECK(a.tail(12).allFinite());
  CHECK(a(a.size() - 12) == 0.f);
}

TEST_CASE("dmm: the motion threshold drops small changes of the maps") {
  DescriptorParams p = small_dmm();
  test::PersonPose pose;
  pose.motion = test::Motion::wave, pose.points = 3000;
  auto moved = [&](double threshold) {
    p.motion_threshold = threshold;
    VoxelDescriptor d(p);
    Eigen::VectorXf f;
    pose.phase = 0.f;
    d.compute(test::make_person(pose, 3), f);
    pose.phase = 0.1f;
    d.compute(test::make_person(pose, 3), f);
    return std::pair{f.sum(), int((f.array() > 0).count())};
  };
  const auto [all, cells] = moved(0.0);
  const auto [big, big_cells] = moved(0.2);
  CHECK(cells > 0);
  CHECK(big_cells < cells);
  CHECK(big < all);
}

TEST_CASE("linear svm: one-vs-rest machines separate classes and round-trip") {
  SplitMix64 rng(9);
  const int d = 6, classes = 3;
  auto sample = [&](int c) {
    Eigen::VectorXf x = 0.3f * Eigen::VectorXf::NullaryExpr(d, [&] { return float(rng.normal()); });
    x(c) += 2.f;
    return x;
  };
  Eigen::MatrixXf X(90, d);
  std::vector<int> y;
  for (int i = 0; i < 90; ++i) X.row(i) = sample(i % classes).transpose(), y.push_back(i % classes);
  LinearSvmClassifier svm(1.0, 200, 1);
  svm.fit(X, y, classes);
  CHECK(svm.dims() == d);
  nlohmann::json j;
  svm.to_json(j);
  LinearSvmClassifier back;
  back.from_json(j);
  int ok = 0;
  Prediction p, q;
  for (int i = 0; i < 60; ++i) {
    const Eigen::VectorXf x = sample(i % classes);
    svm.predict(x, p), back.predict(x, q);
    ok += p.label == i % classes;
    CHECK(p.scores.sum() == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(q.label == p.label);
  }
  CHECK(ok >= 57);
}

TEST_CASE("a dmm-hog model with svm round-trips, checks the hog settings, and runs in the recogniser") {
  auto dir = test::scratch_dir("motion_map_hog");
  RecognitionParams params;
  params.descriptor = small_dmm();
  params.window = hog_window(16, 3, 6);
  params.classifier.type = ClassifierType::svm;
  params.segmenter.fusion = Fusion::off;
  const test::SyntheticModelSpec spec = still_and_wave(50);
  std::vector<Eigen::VectorXf> seqs;
  auto model = test::synthetic_model(params, spec, &seqs);
  CHECK(model->feature_size() == 3 * 9 * 6);
  const auto path = (dir / "hog.model").string();
  model->save(path);
  ActionModel back = ActionModel::load(path);
  CHECK(back.window == model->window);
  CHECK(back.classifier->kind() == "svm");
  Prediction a, b;
  for (size_t i = 0; i < seqs.size(); i += 7) {
    model->predict(seqs[i], a), back.predict(seqs[i], b);
    CHECK(b.label == a.label);
    CHECK(b.confidence == doctest::Approx(a.confidence).epsilon(1e-3));
  }
  CHECK_NOTHROW(back.check_fits(params, "hog.model"));
  RecognitionParams other = params;
  other.window.hog_cells = 4;
  CHECK_THROWS_WITH_AS(back.check_fits(other, "hog.model"), doctest::Contains("recognition.window.hog_cells: model 3, config 4"),
                       InputError);

  ActionRecognizer rec(params, model);
  std::vector<ActionEvent> events;
  int waving = 0, predicted = 0;
  for (int f = 0; f < 50; ++f) {
    test::PersonPose pose;
    pose.motion = test::Motion::wave, pose.phase = float(f) / 30.f + 0.5f, pose.points = 1500;
    auto cloud = test::make_person(pose, uint64_t(7000 + f));
    rec.update(f / 30.0, {{1, {0, 0, 0.9f}, {0.6f, 0.3f, 1.75f}, &cloud}}, events);
    const TrackStatus* st = rec.status_of(1);
    REQUIRE(st);
    if (!st->classifier_label.empty()) ++predicted, waving += st->classifier_label == "hand_waving";
  }
  CHECK(predicted >= 50 - params.window.length);
  CHECK(waving >= predicted * 9 / 10);
}

TEST_CASE("a dmm-hog model with the profile and the kelm block kernel round-trips and checks its settings") {
  auto dir = test::scratch_dir("motion_map_hog_blocks");
  RecognitionParams params;
  params.descriptor = small_dmm();
  params.window = hog_window(16, 3, 6);
  params.window.pyramid_levels = 2, params.window.hog_profile = true;
  params.classifier.type = ClassifierType::kelm, params.classifier.kelm_kernel = KelmKernel::blocks, params.classifier.kelm_block_components = 12;
  params.segmenter.fusion = Fusion::off;
  const test::SyntheticModelSpec spec = still_and_wave(40);
  std::vector<Eigen::VectorXf> seqs;
  // A PCA of the whole vector would mix the blocks: refused, naming the key.
  params.classifier.pca_variance = 0.95;
  CHECK_THROWS_WITH_AS(test::synthetic_model(params, spec, &seqs), doctest::Contains("pca_variance = 0"), InputError);
  params.classifier.pca_variance = 0;
  auto model = test::synthetic_model(params, spec, &seqs);
  CHECK(model->feature_blocks().size() == 3 * 3 + 1);
  const auto path = (dir / "blocks.model").string();
  model->save(path);
  ActionModel back = ActionModel::load(path);
  CHECK(back.window.hog_profile);
  CHECK(back.classifier_params.kelm_kernel == KelmKernel::blocks);
  Prediction a, b;
  for (size_t i = 0; i < seqs.size(); ++i) {
    model->predict(seqs[i], a), back.predict(seqs[i], b);
    CHECK(b.label == a.label);
    CHECK(b.confidence == doctest::Approx(a.confidence).epsilon(1e-3));
  }
  CHECK_NOTHROW(back.check_fits(params, "blocks.model"));
  // A file whose blocks are not the pooling's is refused, even when the classifier itself is
  // consistent (here: the profile's block, kept as it is, split in two).
  {
    std::ifstream in(path, std::ios::binary);
    nlohmann::json j = nlohmann::json::from_cbor(in);
    auto& blocks = j["classifier"]["blocks"];
    nlohmann::json first = blocks.back(), second = first;
    REQUIRE(first["basis"]["rows"] == 0);
    const auto& raw = first["mean"]["data"].get_binary();
    std::vector<float> mean(raw.size() / sizeof(float));
    std::memcpy(mean.data(), raw.data(), raw.size());
    const size_t half = mean.size() / 2;
    first["width"] = half, second["width"] = mean.size() - half;
    auto floats = [](const float* p, size_t n) {  // a float block as the model file stores it
      std::vector<std::uint8_t> b(n * sizeof(float));
      std::memcpy(b.data(), p, b.size());
      return nlohmann::json::binary(std::move(b));
    };
    first["mean"] = {{"rows", half}, {"cols", 1}, {"data", floats(mean.data(), half)}};
    second["mean"] = {{"rows", mean.size() - half}, {"cols", 1}, {"data", floats(mean.data() + half, mean.size() - half)}};
    blocks.back() = first;
    blocks.push_back(second);
    const auto bytes = nlohmann::json::to_cbor(j);
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }
  CHECK_THROWS_WITH_AS(ActionModel::load(path), doctest::Contains("expected the pooling's 10 blocks"), InputError);
  RecognitionParams other = params;
  other.window.hog_profile = false;
  CHECK_THROWS_WITH_AS(back.check_fits(other, "blocks.model"),
                       doctest::Contains("recognition.window.hog_profile: model true, config false"), InputError);
}

TEST_CASE("hog pooling needs depth motion maps") {
  ActionModel m;
  m.descriptor = test::thesis_descriptor();  // flow velocities, not maps
  m.window = hog_window(4, 2, 4);
  m.classes = {"a"};
  std::vector<Eigen::VectorXf> seqs{Eigen::VectorXf::Zero(m.sequence_size())};
  CHECK_THROWS_AS(m.train(seqs, {0}), InputError);
}
