#include "actiond/recognition/linear_svm.hpp"

#include "actiond/core/error.hpp"
#include "actiond/recognition/random.hpp"
#include "json_matrix.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace actiond::recognition {

namespace {

// Dual coordinate descent for one machine (labels +-1); X in double with a trailing 1 column.
Eigen::VectorXd fit_one(const Eigen::MatrixXd& X, const Eigen::VectorXd& sq_norms, const std::vector<double>& y,
                        double C, int passes, SplitMix64& rng) {
  const Eigen::Index n = X.rows();
  Eigen::VectorXd w = Eigen::VectorXd::Zero(X.cols()), alpha = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Index> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index(0));
  for (int pass = 0; pass < passes; ++pass) {
    for (Eigen::Index i = n - 1; i > 0; --i)  // Fisher-Yates with our generator (reproducible)
      std::swap(order[size_t(i)], order[size_t(rng.uniform() * double(i + 1)) % size_t(i + 1)]);
    double largest_step = 0;
    for (Eigen::Index i : order) {
      if (sq_norms(i) <= 0) continue;
      const double grad = y[size_t(i)] * X.row(i).dot(w) - 1;
      const double a = std::clamp(alpha(i) - grad / sq_norms(i), 0.0, C);
      const double step = a - alpha(i);
      if (step == 0) continue;
      w.noalias() += (step * y[size_t(i)]) * X.row(i).transpose();
      alpha(i) = a;
      largest_step = std::max(largest_step, std::abs(step));
    }
    if (largest_step < 1e-4 * C) break;
  }
  return w;
}

}  // namespace

void LinearSvmClassifier::fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) {
  const Eigen::Index n = X.rows(), d = X.cols();
  if (n == 0 || classes <= 0 || size_t(n) != y.size()) throw InputError("svm: no training samples");
  Eigen::MatrixXd Xb(n, d + 1);
  Xb.leftCols(d) = X.cast<double>();
  // The bias feature at the samples' RMS norm: a constant 1 beside features of norm ~10 would
  // make the (regularised) bias expensive, and with 1 class against 19 the bias matters.
  const double bias_feature = std::max(1.0, std::sqrt(Xb.leftCols(d).rowwise().squaredNorm().mean()));
  Xb.col(d).setConstant(bias_feature);
  const Eigen::VectorXd sq_norms = Xb.rowwise().squaredNorm();
  linear_.weights.resize(d, classes);
  linear_.bias.resize(classes);
  SplitMix64 rng(static_cast<uint64_t>(seed_));
  std::vector<double> yc(static_cast<size_t>(n));
  for (int c = 0; c < classes; ++c) {
    bool any = false;
    for (Eigen::Index i = 0; i < n; ++i) yc[size_t(i)] = y[size_t(i)] == c ? 1.0 : -1.0, any = any || y[size_t(i)] == c;
    if (!any) {  // a class without samples can never win
      linear_.weights.col(c).setZero(), linear_.bias(c) = -1e30f;
      continue;
    }
    const Eigen::VectorXd w = fit_one(Xb, sq_norms, yc, c_, std::max(1, iterations_), rng);
    linear_.weights.col(c) = w.head(d).cast<float>();
    linear_.bias(c) = float(w(d) * bias_feature);
  }
}

void LinearSvmClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const { linear_.predict(x, out); }

void LinearSvmClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = "svm";
  j["c"] = c_;
  j["iterations"] = iterations_;
  linear_.to_json(j);
}

void LinearSvmClassifier::from_json(const nlohmann::json& j) {
  c_ = json_io::get<double>(j, "c", "classifier");
  iterations_ = json_io::get<int>(j, "iterations", "classifier");
  linear_.from_json(j);
}

}  // namespace actiond::recognition
