#include "actiond/recognition/sequence_normaliser.hpp"
#include "actiond/recognition/sequence_window.hpp"

#include "test_support.hpp"
#include "thesis_setting.hpp"

using namespace actiond::recognition;

namespace {
FrameDescriptors ramp(int n) {
  FrameDescriptors c;
  for (int i = 0; i < n; ++i) c.push_back(Eigen::Vector2f(float(i), float(10 * i)));
  return c;
}
}  // namespace

TEST_CASE("a short clip is stretched over the window by linear interpolation") {
  Eigen::VectorXf s = interpolate_sequence(ramp(4), 10);
  REQUIRE(s.size() == 20);
  for (int i = 0; i < 10; ++i) {
    CHECK(s(2 * i) == doctest::Approx(i * 3.0 / 9.0));
    CHECK(s(2 * i + 1) == doctest::Approx(10 * i * 3.0 / 9.0));
  }
  WindowParams p = actiond::test::thesis_window();
  CHECK(training_sequences(ramp(4), p).size() == 1);
  CHECK(training_sequences({}, p).empty());
}

TEST_CASE("Table 6.1 samplings of a long clip") {
  CHECK(window_indices(30, 10) == std::vector<int>{10, 11, 12, 13, 14, 15, 16, 17, 18, 19});
  CHECK(uniform_indices(19, 10) == std::vector<int>{0, 2, 4, 6, 8, 10, 12, 14, 16, 18});
  auto m = mixed_indices(60, 10, 2);  // centred 20 frames, sampled uniformly
  CHECK(m.front() == 20);
  CHECK(m.back() == 39);
  WindowParams p = actiond::test::thesis_window();
  p.train_sampling = Sampling::sliding;
  p.sliding_stride = 2;
  auto seqs = training_sequences(ramp(20), p);
  CHECK(seqs.size() == 6);  // starts 0,2,...,10
  CHECK(seqs.front()(0) == 0.f);
  CHECK(seqs.back()(0) == 10.f);
  CHECK(seqs.back()(18) == 19.f);
  p.train_sampling = Sampling::window;
  CHECK(test_sequence(ramp(20), p)(0) == 5.f);
}

TEST_CASE("the rolling window keeps the last frames, oldest first") {
  RollingWindow w(3, 2);
  Eigen::VectorXf s;
  for (int i = 0; i < 5; ++i) {
    float d[2] = {float(i), float(-i)};
    w.push(d);
    CHECK(w.full() == (i >= 2));
  }
  w.sequence(s);
  CHECK(s(0) == 2.f);
  CHECK(s(2) == 3.f);
  CHECK(s(4) == 4.f);
  CHECK(s(5) == -4.f);
}

TEST_CASE("normalisation of the whole sequence") {
  Eigen::MatrixXf X(4, 3);
  X << 1, 10, 5, 2, 20, 5, 3, 30, 5, 4, 40, 5;
  SequenceNormaliser z;
  z.kind = Normalisation::zscore;
  z.fit(X);
  Eigen::MatrixXf Y = X;
  z.apply_rows(Y);
  CHECK(Y.col(0).mean() == doctest::Approx(0).scale(1));
  CHECK(std::sqrt(Y.col(1).squaredNorm() / 3) == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(Y.col(2).norm() == doctest::Approx(0).scale(1));  // a constant dimension stays 0
  Eigen::VectorXf v(3);
  v << 3, 4, 0;
  SequenceNormaliser l2;
  l2.kind = Normalisation::l2;
  l2.apply(v);
  CHECK(v(0) == doctest::Approx(0.6));
  CHECK(v(1) == doctest::Approx(0.8));
}
