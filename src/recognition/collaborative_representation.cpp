#include "actiond/recognition/collaborative_representation.hpp"

#include "actiond/core/error.hpp"
#include "json_matrix.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace actiond::recognition {

void CollaborativeRepresentationClassifier::fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) {
  const Eigen::Index n = X.rows(), d = X.cols();
  if (n == 0 || classes <= 0 || size_t(n) != y.size()) throw InputError("crc: no training samples");
  classes_ = classes;
  start_.assign(size_t(classes) + 1, 0);
  for (int c : y) start_[size_t(c) + 1]++;
  for (int c = 0; c < classes; ++c) start_[size_t(c) + 1] += start_[size_t(c)];
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  samples_.resize(n, d);
  for (Eigen::Index i = 0; i < n; ++i) {
    const float norm = X.row(i).norm();
    samples_.row(fill[size_t(y[size_t(i)])]++) = norm > 0 ? Eigen::RowVectorXf(X.row(i) / norm) : X.row(i);
  }
  prepare();
}

void CollaborativeRepresentationClassifier::prepare() {
  // P = (A'A + lambda I)^-1 A' = A' (A A' + lambda I)^-1 with A = samples_' (d x n): the smaller
  // of the n x n and d x d systems is solved. The unit columns make diag(A'A) = 1, so lambda is
  // relative to a sample's own energy.
  const Eigen::MatrixXd S = samples_.cast<double>();
  const bool dual = S.rows() < S.cols();
  Eigen::MatrixXd G = dual ? Eigen::MatrixXd(S * S.transpose()) : Eigen::MatrixXd(S.transpose() * S);
  G.diagonal().array() += lambda_;
  Eigen::LLT<Eigen::MatrixXd> llt(G);
  if (llt.info() != Eigen::Success) throw InputError("crc: the regularised Gram matrix is not positive definite");
  if (dual)
    projection_ = llt.solve(S).cast<float>();  // (S S' + lambda I)^-1 S: n x d
  else
    projection_ = llt.solve(S.transpose()).transpose().cast<float>();  // S (S'S + lambda I)^-1: n x d
}

void CollaborativeRepresentationClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const {
  const float norm = x.norm();
  u_ = x;  // no allocation once u_ has the size
  if (norm > 0) u_ /= norm;
  alpha_.noalias() = projection_ * u_;
  dots_.noalias() = samples_ * u_;  // A_c' u for every class at once
  r_.resize(classes_);
  float best_r = std::numeric_limits<float>::infinity();
  Eigen::Index best = 0;
  for (int c = 0; c < classes_; ++c) {
    const int a = start_[size_t(c)], m = start_[size_t(c) + 1] - a;
    if (m == 0) {
      r_(c) = std::numeric_limits<float>::infinity();  // a class without samples never wins
      continue;
    }
    // |u - A_c alpha_c|^2 = |u|^2 - 2 alpha_c' (A_c' u) + |A_c alpha_c|^2, with A_c' u from the one product above.
    const auto ac = alpha_.segment(a, m);
    recon_.noalias() = samples_.middleRows(a, m).transpose() * ac;
    const float fit = recon_.squaredNorm();
    const float cross = ac.dot(dots_.segment(a, m));
    const float res = std::sqrt(std::max(0.f, u_.squaredNorm() - 2 * cross + fit));
    r_(c) = res / std::max(ac.norm(), 1e-12f);
    if (r_(c) < best_r) best_r = r_(c), best = c;
  }
  out.scores.resize(classes_);
  const float ref = std::max(best_r, 1e-12f);
  for (int c = 0; c < classes_; ++c) out.scores(c) = std::exp(-(r_(c) / ref - 1.f) / kTemperature);
  out.scores /= out.scores.sum();
  out.label = int(best);
  out.confidence = out.scores(best);
}

void CollaborativeRepresentationClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = "crc";
  j["lambda"] = lambda_;
  j["class_start"] = start_;
  j["samples"] = json_io::matrix(samples_);
}

void CollaborativeRepresentationClassifier::from_json(const nlohmann::json& j) {
  const std::string w = "classifier";
  lambda_ = json_io::get<double>(j, "lambda", w);
  start_ = json_io::get<std::vector<int>>(j, "class_start", w);
  samples_ = json_io::read_matrix<Eigen::MatrixXf>(j, "samples", w);
  if (start_.size() < 2 || start_.front() != 0 || start_.back() != samples_.rows() ||
      !std::is_sorted(start_.begin(), start_.end()))
    throw InputError("model file: classifier.class_start: expected increasing row offsets ending at " +
                     std::to_string(samples_.rows()));
  if (!(lambda_ > 0)) throw InputError("model file: classifier.lambda: expected > 0");
  classes_ = int(start_.size()) - 1;
  prepare();
}

}  // namespace actiond::recognition
