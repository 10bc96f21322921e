#include "actiond/recognition/nearest_neighbour.hpp"

#include "json_matrix.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace actiond::recognition {

void NearestNeighbourClassifier::fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) {
  classes_ = classes;
  labels_ = y;
  const Eigen::Index n = X.rows(), d = X.cols();
  whiten_.resize(0, 0);
  if (metric_ == Metric::mahalanobis && n > 1) {
    // Pooled within-class covariance, in double for the Cholesky factor.
    Eigen::MatrixXd means = Eigen::MatrixXd::Zero(classes, d);
    std::vector<int> count(size_t(classes), 0);
    for (Eigen::Index i = 0; i < n; ++i) means.row(y[size_t(i)]) += X.row(i).cast<double>(), count[size_t(y[size_t(i)])]++;
    for (int c = 0; c < classes; ++c)
      if (count[size_t(c)]) means.row(c) /= count[size_t(c)];
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(d, d);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::RowVectorXd r = X.row(i).cast<double>() - means.row(y[size_t(i)]);
      S.noalias() += r.transpose() * r;
    }
    S /= double(std::max<Eigen::Index>(1, n - classes));
    const double s = std::clamp(shrinkage_, 0.0, 1.0);
    const double scale = std::max(S.trace() / double(d), 1e-12);
    S = (1 - s) * S + s * scale * Eigen::MatrixXd::Identity(d, d);
    Eigen::LLT<Eigen::MatrixXd> llt(S);
    Eigen::MatrixXd L = llt.matrixL();
    // W = L^-1, so that |W (a - b)| is the Mahalanobis distance.
    whiten_ = L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d)).cast<float>();
  }
  samples_ = whiten_.size() ? Eigen::MatrixXf(X * whiten_.transpose()) : X;
  sq_norms_ = samples_.rowwise().squaredNorm();

  // tau: median leave-one-out nearest-neighbour distance on up to 500 samples.
  const Eigen::Index m = std::min<Eigen::Index>(n, 500);
  std::vector<float> nn;
  const Eigen::Index step = std::max<Eigen::Index>(1, n / std::max<Eigen::Index>(1, m));
  for (Eigen::Index i = 0; i < n; i += step) {
    Eigen::VectorXf dd = (samples_.rowwise() - samples_.row(i)).rowwise().squaredNorm();
    dd(i) = std::numeric_limits<float>::infinity();
    nn.push_back(std::sqrt(dd.minCoeff()));
  }
  tau_ = 1.f;
  if (!nn.empty()) {
    std::nth_element(nn.begin(), nn.begin() + ptrdiff_t(nn.size() / 2), nn.end());
    tau_ = std::max(nn[nn.size() / 2], 1e-6f);
  }
}

void NearestNeighbourClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const {
  out.scores.setZero(classes_);
  out.label = -1, out.confidence = 0;
  const Eigen::Index n = samples_.rows();
  if (n == 0) return;
  if (whiten_.size())
    z_.noalias() = whiten_ * x;
  else
    z_ = x;
  dist_.noalias() = samples_ * z_;
  dist_ = (sq_norms_ - 2.f * dist_).array() + z_.squaredNorm();
  dist_ = dist_.cwiseMax(0.f);
  const double two_tau2 = 2.0 * double(tau_) * double(tau_);
  if (k_ <= 1) {
    for (int c = 0; c < classes_; ++c) out.scores(c) = std::numeric_limits<float>::infinity();
    for (Eigen::Index i = 0; i < n; ++i) {
      int c = labels_[size_t(i)];
      out.scores(c) = std::min(out.scores(c), dist_(i));
    }
    float dmin = out.scores.minCoeff();
    for (int c = 0; c < classes_; ++c) out.scores(c) = float(std::exp(-(double(out.scores(c)) - dmin) / two_tau2));
  } else {
    const int k = int(std::min<Eigen::Index>(k_, n));
    order_.resize(size_t(n));
    std::iota(order_.begin(), order_.end(), 0);
    std::partial_sort(order_.begin(), order_.begin() + k, order_.end(),
                      [&](int a, int b) { return dist_(a) < dist_(b); });
    for (int i = 0; i < k; ++i) {
      int s = order_[size_t(i)];
      out.scores(labels_[size_t(s)]) += 1.f / (std::sqrt(dist_(s)) + 0.01f * tau_);
    }
  }
  float total = out.scores.sum();
  if (total > 0) out.scores /= total;
  Eigen::Index best;
  out.confidence = out.scores.maxCoeff(&best);
  out.label = int(best);
}

void NearestNeighbourClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = kind();
  j["k"] = k_;
  j["metric"] = json_io::name(metric_);
  j["shrinkage"] = shrinkage_;
  j["classes"] = classes_;
  j["tau"] = tau_;
  j["labels"] = labels_;
  j["whiten"] = json_io::matrix(whiten_);
  j["samples"] = json_io::matrix(samples_);
}

void NearestNeighbourClassifier::from_json(const nlohmann::json& j) {
  const std::string w = "classifier";
  k_ = json_io::get<int>(j, "k", w);
  metric_ = json_io::get<Metric>(j, "metric", w);
  shrinkage_ = json_io::get<double>(j, "shrinkage", w);
  classes_ = json_io::get<int>(j, "classes", w);
  tau_ = json_io::get<float>(j, "tau", w);
  labels_ = json_io::get<std::vector<int>>(j, "labels", w);
  whiten_ = json_io::read_matrix<Eigen::MatrixXf>(j, "whiten", w);
  samples_ = json_io::read_matrix<Eigen::MatrixXf>(j, "samples", w);
  if (size_t(samples_.rows()) != labels_.size())
    throw InputError("model file: classifier: " + std::to_string(samples_.rows()) + " samples but " +
                     std::to_string(labels_.size()) + " labels");
  for (int l : labels_)
    if (l < 0 || l >= classes_) throw InputError("model file: classifier.labels: label out of range");
  if (whiten_.size() && (whiten_.rows() != samples_.cols() || whiten_.cols() != samples_.cols()))
    throw InputError("model file: classifier.whiten: expected a square matrix of the samples' dimension");
  if (k_ < 1) throw InputError("model file: classifier: bad k");
  sq_norms_ = samples_.rowwise().squaredNorm();
}

}  // namespace actiond::recognition
