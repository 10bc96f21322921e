#include "actiond/recognition/linear_discriminant.hpp"

#include "actiond/core/error.hpp"
#include "json_matrix.hpp"

#include <Eigen/Dense>

namespace actiond::recognition {

void LinearDiscriminantClassifier::fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) {
  const Eigen::Index n = X.rows(), d = X.cols();
  if (n == 0 || classes <= 0 || size_t(n) != y.size()) throw InputError("lda: no training samples");
  // Class means and the pooled within-class scatter, in double: sums over thousands of samples.
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(classes, d);
  std::vector<int> count(size_t(classes), 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    mean.row(y[size_t(i)]) += X.row(i).cast<double>();
    ++count[size_t(y[size_t(i)])];
  }
  for (int c = 0; c < classes; ++c)
    if (count[size_t(c)]) mean.row(c) /= double(count[size_t(c)]);
  Eigen::MatrixXd centred(n, d);
  for (Eigen::Index i = 0; i < n; ++i) centred.row(i) = X.row(i).cast<double>() - mean.row(y[size_t(i)]);
  Eigen::MatrixXd S = (centred.transpose() * centred) / double(std::max<Eigen::Index>(1, n - classes));
  const double s = std::clamp(shrinkage_, 0.0, 1.0);
  const double scale = std::max(S.trace() / double(d), 1e-12);
  S *= (1.0 - s);
  S.diagonal().array() += s * scale;
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) throw InputError("lda: the shared covariance is not positive definite");
  const Eigen::MatrixXd W = llt.solve(mean.transpose());  // d x classes
  linear_.weights = W.cast<float>();
  linear_.bias.resize(classes);
  for (int c = 0; c < classes; ++c)
    // A class without samples can never win.
    linear_.bias(c) = count[size_t(c)] ? float(-0.5 * mean.row(c).dot(W.col(c))) : -1e30f;
}

void LinearDiscriminantClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const { linear_.predict(x, out); }

void LinearDiscriminantClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = "lda";
  j["shrinkage"] = shrinkage_;
  linear_.to_json(j);
}

void LinearDiscriminantClassifier::from_json(const nlohmann::json& j) {
  shrinkage_ = json_io::get<double>(j, "shrinkage", "classifier");
  linear_.from_json(j);
}

}  // namespace actiond::recognition
