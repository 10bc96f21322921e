#include "actiond/recognition/gaussian_mixture.hpp"
#include "actiond/recognition/kernel_ridge.hpp"
#include "actiond/recognition/linear_discriminant.hpp"
#include "actiond/recognition/nearest_neighbour.hpp"
#include "actiond/recognition/pca.hpp"
#include "actiond/recognition/random.hpp"

#include "actiond/core/error.hpp"
#include "test_support.hpp"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

using namespace actiond::recognition;

namespace {

struct Blobs {
  Eigen::MatrixXf X;
  std::vector<int> y;
};

// `classes` Gaussian blobs in `d` dimensions; `stretch` scales the first dimension's noise
// (nuisance variance that misleads the Euclidean distance).
Blobs blobs(int classes, int per_class, int d, float spread, float stretch, uint64_t seed) {
  SplitMix64 rng(seed);
  Blobs b;
  b.X.resize(classes * per_class, d);
  for (int c = 0; c < classes; ++c)
    for (int i = 0; i < per_class; ++i) {
      int r = c * per_class + i;
      for (int k = 0; k < d; ++k) {
        // The first half of the dimensions are nuisance, the classes differ in the second half.
        const int nuisance = stretch > 1.f ? d / 2 : 1;
        float centre = (k == nuisance + c % (d - nuisance)) ? 1.f : 0.f;
        float sd = k < nuisance ? spread * stretch : spread;
        b.X(r, k) = centre + sd * float(rng.normal());
      }
      b.y.push_back(c);
    }
  return b;
}

// Class 0 at +-(2, 2), class 1 at +-(2, -2), n samples per cluster: both classes have their mean
// at the origin and the same per-dimension variances (no line separates them either).
Blobs two_cluster_classes(int n, SplitMix64& rng) {
  Blobs b;
  b.X.resize(4 * n, 2);
  for (int i = 0; i < 4 * n; ++i) {
    const int q = i % 4;
    const float cx = q % 2 ? -2.f : 2.f, cy = q < 2 ? cx : -cx;
    b.X(i, 0) = cx + 0.3f * float(rng.normal()), b.X(i, 1) = cy + 0.3f * float(rng.normal());
    b.y.push_back(q < 2 ? 0 : 1);
  }
  return b;
}

double accuracy(const Classifier& clf, const Blobs& test) {
  Prediction p;
  int ok = 0;
  for (Eigen::Index i = 0; i < test.X.rows(); ++i) {
    clf.predict(test.X.row(i).transpose(), p);
    ok += p.label == test.y[size_t(i)];
    CHECK(p.scores.sum() == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(p.confidence == doctest::Approx(p.scores.maxCoeff()));
  }
  return double(ok) / double(test.X.rows());
}

}  // namespace

TEST_CASE("nearest neighbour, k-NN and a Gaussian mixture separate well separated classes") {
  Blobs train = blobs(4, 40, 6, 0.2f, 1.f, 1), test = blobs(4, 40, 6, 0.2f, 1.f, 2);
  NearestNeighbourClassifier nn(1, Metric::euclidean, 0.2), knn(5, Metric::euclidean, 0.2), mah(1, Metric::mahalanobis, 0.2);
  ClassifierParams gp;
  gp.gmm_components = 2;
  GaussianMixtureClassifier gmm(gp);
  LinearDiscriminantClassifier lda(0.2);
  for (Classifier* c : std::initializer_list<Classifier*>{&nn, &knn, &mah, &gmm, &lda}) {
    c->fit(train.X, train.y, 4);
    CHECK(accuracy(*c, test) >= 0.95);
  }
  Prediction p;
  knn.predict(test.X.row(0).transpose(), p);
  CHECK(p.confidence > 0.6f);  // a clear case is confident
}

TEST_CASE("Mahalanobis discounts a high-variance nuisance dimension that fools Euclidean") {
  Blobs train = blobs(3, 60, 10, 0.3f, 15.f, 3), test = blobs(3, 60, 10, 0.3f, 15.f, 4);
  NearestNeighbourClassifier euc(1, Metric::euclidean, 0.0), mah(1, Metric::mahalanobis, 0.05);
  euc.fit(train.X, train.y, 3);
  mah.fit(train.X, train.y, 3);
  double ae = accuracy(euc, test), am = accuracy(mah, test);
  CHECK(am >= 0.85);
  CHECK(am > ae + 0.2);
}

TEST_CASE("linear discriminants: a shared covariance discounts the nuisance dimensions too; the model round-trips") {
  Blobs train = blobs(3, 60, 10, 0.3f, 15.f, 3), test = blobs(3, 60, 10, 0.3f, 15.f, 4);
  LinearDiscriminantClassifier lda(0.05);
  lda.fit(train.X, train.y, 3);
  CHECK(accuracy(lda, test) >= 0.85);
  CHECK(lda.dims() == 10);
  nlohmann::json j;
  lda.to_json(j);
  auto back = classifier_from_json(j);
  CHECK(back->kind() == "lda");
  Prediction a, b;
  for (Eigen::Index i = 0; i < 10; ++i) {
    lda.predict(test.X.row(i).transpose(), a);
    back->predict(test.X.row(i).transpose(), b);
    CHECK(a.label == b.label);
    CHECK(a.confidence == doctest::Approx(b.confidence).epsilon(1e-3));
  }
  j["bias"]["rows"] = 4;  // 3 values stored, 4 announced
  CHECK_THROWS_WITH_AS(classifier_from_json(j), doctest::Contains("classifier.bias"), actiond::InputError);
}

TEST_CASE("a mixture of two Gaussians per class models a two-cluster class; one Gaussian cannot") {
  // One diagonal Gaussian per class cannot tell two_cluster_classes apart.
  SplitMix64 rng(7);
  Blobs train = two_cluster_classes(50, rng), test = two_cluster_classes(50, rng);
  for (Covariance cov : {Covariance::diagonal, Covariance::full}) {
    ClassifierParams p2, p1;
    p2.gmm_components = 2, p1.gmm_components = 1;
    p2.gmm_covariance = p1.gmm_covariance = cov;
    GaussianMixtureClassifier g2(p2), g1(p1);
    g2.fit(train.X, train.y, 2);
    g1.fit(train.X, train.y, 2);
    CHECK(accuracy(g2, test) >= 0.97);
    if (cov == Covariance::diagonal) CHECK(accuracy(g1, test) < 0.8);
  }
}

TEST_CASE("kernel ridge (kelm) separates a two-cluster class that linear discriminants cannot; the model round-trips") {
  SplitMix64 rng(21);
  Blobs train = two_cluster_classes(40, rng), test = two_cluster_classes(50, rng);
  KernelRidgeClassifier kelm(100.0, 1.0);
  kelm.fit(train.X, train.y, 2);
  LinearDiscriminantClassifier lda(0.2);
  lda.fit(train.X, train.y, 2);
  CHECK(kelm.dims() == 2);
  CHECK(accuracy(kelm, test) >= 0.97);
  CHECK(accuracy(lda, test) < 0.8);
  nlohmann::json j;
  kelm.to_json(j);
  auto back = classifier_from_json(j);
  CHECK(back->kind() == "kelm");
  Prediction p, q;
  for (Eigen::Index i = 0; i < test.X.rows(); ++i) {
    kelm.predict(test.X.row(i).transpose(), p), back->predict(test.X.row(i).transpose(), q);
    CHECK(q.label == p.label);
    CHECK(q.confidence == doctest::Approx(p.confidence).epsilon(1e-3));
  }
  j["alpha"]["rows"] = 3;
  CHECK_THROWS_AS(classifier_from_json(j), actiond::InputError);
}

namespace {

// Three classes over three blocks of 6 values and a block of 2, each block near its class's own
// centre; with `outliers`, one of the long blocks of each sample is far from every centre (a view
// or part unlike anything in training).
Blobs block_classes(int per_class, bool outliers, SplitMix64& rng) {
  Blobs b;
  b.X.resize(3 * per_class, 20);
  for (int i = 0; i < 3 * per_class; ++i) {
    const int c = i % 3, odd = outliers ? int(rng.next() % 3) : -1;
    for (int k = 0; k < 20; ++k) {
      const int block = k < 18 ? k / 6 : 3;
      const float centre = (k % 6 == c || (block == 3 && k - 18 == c % 2)) ? 1.f : 0.f;
      b.X(i, k) = block == odd ? 3.f * float(rng.normal()) + 2.f : centre + 0.2f * float(rng.normal());
    }
    b.y.push_back(c);
  }
  return b;
}

}  // namespace

TEST_CASE("kelm block kernel: a block unlike the training samples costs its share only; reduced blocks round-trip") {
  SplitMix64 rng(5);
  Blobs train = block_classes(30, false, rng), test = block_classes(30, true, rng);
  const std::vector<int> widths{6, 6, 6, 2};
  KernelRidgeClassifier gaussian(100.0, 1.0), blocks(100.0, 1.0, 3);
  blocks.set_blocks(widths);
  gaussian.fit(train.X, train.y, 3);
  blocks.fit(train.X, train.y, 3);
  CHECK(blocks.dims() == 20);
  const double a_blocks = accuracy(blocks, test), a_gaussian = accuracy(gaussian, test);
  CHECK(a_blocks >= 0.95);
  CHECK(a_gaussian < a_blocks - 0.2);
  // The batch gives each column's prediction alone; the file gives the same predictions.
  nlohmann::json j;
  blocks.to_json(j);
  CHECK(j["kernel"] == "blocks");
  CHECK(j["samples"]["cols"] == 3 * 3 + 2);  // the long blocks reduced to 3 components, the short one kept
  auto back = classifier_from_json(j);
  CHECK(back->dims() == 20);
  const Eigen::MatrixXf cols = test.X.topRows(5).transpose();
  std::vector<Prediction> batch(5);
  back->predict_columns(cols.data(), 5, batch);
  Prediction p;
  for (int i = 0; i < 5; ++i) {
    blocks.predict(cols.col(i), p);
    CHECK(batch[size_t(i)].label == p.label);
    CHECK(batch[size_t(i)].confidence == doctest::Approx(p.confidence).epsilon(1e-3));
  }
  // Malformed files and blocks that do not cover the features are errors naming them.
  nlohmann::json bad = j;
  bad["blocks"][0]["width"] = 7;
  CHECK_THROWS_WITH_AS(classifier_from_json(bad), doctest::Contains("classifier.blocks[0]"), actiond::InputError);
  bad = j;
  bad["blocks"].erase(3);
  CHECK_THROWS_WITH_AS(classifier_from_json(bad), doctest::Contains("classifier.blocks"), actiond::InputError);
  bad = j;
  bad["kernel"] = "poly";
  CHECK_THROWS_AS(classifier_from_json(bad), actiond::InputError);
  KernelRidgeClassifier short_blocks(100.0, 1.0, 3);
  short_blocks.set_blocks({6, 6});
  CHECK_THROWS_WITH_AS(short_blocks.fit(train.X, train.y, 3), doctest::Contains("blocks of 12 values"), actiond::InputError);
}

TEST_CASE("PCA finds a low-dimensional subspace") {
  SplitMix64 rng(11);
  const int n = 200, d = 50;
  Eigen::MatrixXf basis(3, d);
  for (int i = 0; i < basis.size(); ++i) basis.data()[i] = float(rng.normal());
  Eigen::MatrixXf X(n, d);
  for (int i = 0; i < n; ++i) {
    Eigen::RowVector3f c(3.f * float(rng.normal()), 2.f * float(rng.normal()), float(rng.normal()));
    X.row(i) = c * basis;
    for (int k = 0; k < d; ++k) X(i, k) += 0.01f * float(rng.normal()) + 5.f;
  }
  Pca pca;
  pca.fit(X, 0.999, 20);
  CHECK(pca.dims() == 3);
  Eigen::MatrixXf I = pca.components * pca.components.transpose();
  CHECK((I - Eigen::MatrixXf::Identity(3, 3)).norm() < 1e-4f);
  // Reconstruction from 3 components is near exact.
  Eigen::VectorXf z;
  Eigen::VectorXf x = X.row(5).transpose();
  pca.project(x, z);
  Eigen::VectorXf back = pca.components.transpose() * z + pca.mean;
  CHECK((back - x).norm() < 0.05f * (x - pca.mean).norm());
  CHECK(pca.variances(0) > pca.variances(1));
  Pca capped;
  capped.fit(X, 1.0, 2);
  CHECK(capped.dims() == 2);
}
