#include "actiond/recognition/kernel_ridge.hpp"

#include "actiond/core/error.hpp"
#include "column_product.hpp"
#include "json_matrix.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace actiond::recognition {

void KernelRidgeClassifier::fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) {
  const Eigen::Index n = X.rows();
  if (n == 0 || classes <= 0 || size_t(n) != y.size()) throw InputError("kelm: no training samples");
  samples_ = X;
  sq_norms_ = X.rowwise().squaredNorm();
  // Squared distances from the Gram matrix: |a - b|^2 = |a|^2 + |b|^2 - 2 a'b.
  const Eigen::MatrixXd Xd = X.cast<double>();
  const Eigen::VectorXd sq = sq_norms_.cast<double>();
  Eigen::MatrixXd D = -2 * (Xd * Xd.transpose());
  D.colwise() += sq;
  D.rowwise() += sq.transpose();
  D = D.cwiseMax(0.0);
  const double mean_d = n > 1 ? D.sum() / double(n * (n - 1)) : 1.0;
  gamma_ = float(gamma_scale_ / std::max(mean_d, 1e-12));
  Eigen::MatrixXd K = (-double(gamma_) * D).array().exp().matrix();
  K.diagonal().array() += 1.0 / c_;
  Eigen::MatrixXd T = Eigen::MatrixXd::Constant(n, classes, -1.0);
  for (Eigen::Index i = 0; i < n; ++i) T(i, y[size_t(i)]) = 1.0;
  Eigen::LLT<Eigen::MatrixXd> llt(K);
  if (llt.info() != Eigen::Success) throw InputError("kelm: the regularised kernel matrix is not positive definite");
  alpha_ = llt.solve(T).cast<float>();
}

void KernelRidgeClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const {
  predict_columns(x.data(), 1, std::span<Prediction>(&out, 1));
}

void KernelRidgeClassifier::predict_columns(const float* Z, int cols, std::span<Prediction> out) const {
  // One pass over the n x d training samples (2.8 MB for the default model) for all columns.
  const Eigen::Index n = samples_.rows(), d = samples_.cols();
  if (kernels_.size() < size_t(n) * size_t(cols)) kernels_.resize(size_t(n) * size_t(cols) * 2);
  multiply_columns(samples_.data(), int(n), int(d), Z, cols, kernels_.data());
  for (int j = 0; j < cols; ++j) {
    const float xx = Eigen::Map<const Eigen::VectorXf>(Z + j * d, d).squaredNorm();
    Eigen::Map<Eigen::VectorXf> k(kernels_.data() + size_t(j) * size_t(n), n);
    for (Eigen::Index i = 0; i < n; ++i) k(i) = std::exp(-gamma_ * std::max(0.f, xx + sq_norms_(i) - 2 * k(i)));
    g_.noalias() = alpha_.transpose() * k;
    softmax_prediction(g_, kTemperature, out[size_t(j)]);
  }
}

void KernelRidgeClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = "kelm";
  j["c"] = c_, j["gamma_scale"] = gamma_scale_, j["gamma"] = gamma_;
  j["samples"] = json_io::matrix(samples_);
  j["alpha"] = json_io::matrix(alpha_);
}

void KernelRidgeClassifier::from_json(const nlohmann::json& j) {
  const std::string w = "classifier";
  c_ = json_io::get<double>(j, "c", w);
  gamma_scale_ = json_io::get<double>(j, "gamma_scale", w);
  gamma_ = json_io::get<float>(j, "gamma", w);
  samples_ = json_io::read_matrix<Eigen::MatrixXf>(j, "samples", w);
  alpha_ = json_io::read_matrix<Eigen::MatrixXf>(j, "alpha", w);
  if (alpha_.rows() != samples_.rows() || alpha_.cols() < 1)
    throw InputError("model file: classifier.alpha: expected " + std::to_string(samples_.rows()) + " rows");
  if (!(gamma_ > 0)) throw InputError("model file: classifier.gamma: expected > 0");
  sq_norms_ = samples_.rowwise().squaredNorm();
}

}  // namespace actiond::recognition
