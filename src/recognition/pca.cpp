#include "actiond/recognition/pca.hpp"

#include "actiond/recognition/random.hpp"
#include "column_product.hpp"

#include <Eigen/Dense>

#include <algorithm>

namespace actiond::recognition {

void Pca::fit(const Eigen::MatrixXf& X, double variance_fraction, int max_components, uint64_t seed) {
  const Eigen::Index n = X.rows(), d = X.cols();
  mean = X.colwise().mean().transpose();
  Eigen::MatrixXf Xc = X.rowwise() - mean.transpose();
  const float denom = float(std::max<Eigen::Index>(1, n - 1));
  total_variance = Xc.squaredNorm() / denom;
  const Eigen::Index rank = std::min(n - 1, d);
  const Eigen::Index k = std::min<Eigen::Index>(max_components, rank);
  if (k <= 0 || total_variance <= 0) {
    components.resize(0, d), variances.resize(0), projected_mean.resize(0);
    return;
  }
  // Randomised range finder with oversampling and power iterations.
  const Eigen::Index l = std::min<Eigen::Index>(k + 10, std::min(n, d));
  SplitMix64 rng(seed);
  Eigen::MatrixXf omega(d, l);
  for (Eigen::Index j = 0; j < l; ++j)
    for (Eigen::Index i = 0; i < d; ++i) omega(i, j) = float(rng.normal());
  Eigen::MatrixXf Y = Xc * omega;  // n x l
  auto orthonormalise = [](Eigen::MatrixXf& M) {
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(M);
    M = qr.householderQ() * Eigen::MatrixXf::Identity(M.rows(), M.cols());
  };
  orthonormalise(Y);
  for (int it = 0; it < 4; ++it) {
    Eigen::MatrixXf Z = Xc.transpose() * Y;  // d x l
    orthonormalise(Z);
    Y = Xc * Z;
    orthonormalise(Y);
  }
  Eigen::MatrixXf B = Y.transpose() * Xc;  // l x d
  // Eigen-decomposition of the small l x l matrix B B^T gives B's singular vectors.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXf> es(B * B.transpose());
  Eigen::VectorXf ev = es.eigenvalues().reverse();           // descending
  Eigen::MatrixXf U = es.eigenvectors().rowwise().reverse();  // l x l
  Eigen::Index keep = 0;
  double acc = 0;
  for (Eigen::Index i = 0; i < k; ++i) {
    if (ev(i) <= 1e-12f * ev(0)) break;
    acc += ev(i) / denom;
    ++keep;
    if (variance_fraction > 0 && acc >= variance_fraction * total_variance) break;
  }
  components.resize(keep, d);
  variances.resize(keep);
  for (Eigen::Index i = 0; i < keep; ++i) {
    Eigen::VectorXf v = B.transpose() * U.col(i);  // d
    components.row(i) = (v / v.norm()).transpose();
    variances(i) = ev(i) / denom;
  }
  prepare();
}

void Pca::project(const Eigen::VectorXf& x, Eigen::VectorXf& out) const {
  out.resize(components.rows());
  project_columns(x.data(), 1, out.data());
}

void Pca::project_columns(const Eigen::MatrixXf& X, Eigen::MatrixXf& Z) const {
  Z.resize(components.rows(), X.cols());
  project_columns(X.data(), int(X.cols()), Z.data());
}

void Pca::project_columns(const float* X, int cols, float* Z) const {
  const int k = int(components.rows());
  multiply_columns(components.data(), k, int(components.cols()), X, cols, Z);
  Eigen::Map<Eigen::MatrixXf>(Z, k, cols).colwise() -= projected_mean;
}

Eigen::MatrixXf Pca::project_rows(const Eigen::MatrixXf& X) const {
  return (X.rowwise() - mean.transpose()) * components.transpose();
}

}  // namespace actiond::recognition
