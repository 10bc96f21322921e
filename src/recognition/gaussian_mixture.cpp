#include "actiond/recognition/gaussian_mixture.hpp"

#include "actiond/recognition/random.hpp"
#include "json_matrix.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace actiond::recognition {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

double log_sum_exp(const Eigen::VectorXd& v) {
  double m = v.maxCoeff();
  if (!std::isfinite(m)) return m;
  return m + std::log((v.array() - m).exp().sum());
}

// k-means++ seeding then Lloyd iterations: initial responsibilities for EM (hard assignments).
std::vector<int> kmeans(const Eigen::MatrixXd& X, int k, SplitMix64& rng) {
  const Eigen::Index n = X.rows();
  Eigen::MatrixXd centres(k, X.cols());
  centres.row(0) = X.row(Eigen::Index(rng.uniform() * double(n)));
  Eigen::VectorXd d2 = (X.rowwise() - centres.row(0)).rowwise().squaredNorm();
  for (int c = 1; c < k; ++c) {
    double total = d2.sum(), r = rng.uniform() * total;
    Eigen::Index pick = n - 1;
    for (Eigen::Index i = 0; i < n; ++i) {
      r -= d2(i);
      if (r <= 0) {
        pick = i;
        break;
      }
    }
    centres.row(c) = X.row(pick);
    d2 = d2.cwiseMin((X.rowwise() - centres.row(c)).rowwise().squaredNorm());
  }
  std::vector<int> assign(size_t(n), 0);
  for (int it = 0; it < 10; ++it) {
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best;
      (centres.rowwise() - X.row(i)).rowwise().squaredNorm().minCoeff(&best);
      assign[size_t(i)] = int(best);
    }
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, X.cols());
    std::vector<int> count(size_t(k), 0);
    for (Eigen::Index i = 0; i < n; ++i) sum.row(assign[size_t(i)]) += X.row(i), count[size_t(assign[size_t(i)])]++;
    for (int c = 0; c < k; ++c)
      if (count[size_t(c)]) centres.row(c) = sum.row(c) / count[size_t(c)];
  }
  return assign;
}

}  // namespace

void GaussianMixtureClassifier::fit(const Eigen::MatrixXf& Xf, const std::vector<int>& y, int classes) {
  full_ = params_.gmm_covariance == Covariance::full;
  dims_ = int(Xf.cols());
  const int d = dims_;
  classes_.assign(size_t(classes), {});
  SplitMix64 rng(uint64_t(params_.seed) * 0x9E3779B97F4A7C15ull + 7);
  for (int c = 0; c < classes; ++c) {
    std::vector<Eigen::Index> rows;
    for (size_t i = 0; i < y.size(); ++i)
      if (y[i] == c) rows.push_back(Eigen::Index(i));
    const Eigen::Index n = Eigen::Index(rows.size());
    if (n == 0) continue;
    Eigen::MatrixXd X(n, d);
    for (Eigen::Index i = 0; i < n; ++i) X.row(i) = Xf.row(rows[size_t(i)]).cast<double>();
    const int k = std::max(1, std::min<int>(params_.gmm_components, int(n / 3)));
    Eigen::RowVectorXd mu = X.colwise().mean();
    const double mean_var = std::max((X.rowwise() - mu).array().square().sum() / double(std::max<Eigen::Index>(1, n - 1)) / d, 1e-12);
    const double reg = params_.gmm_regularisation * mean_var + 1e-9;

    // Responsibilities, n x k, from k-means.
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(n, k);
    std::vector<int> a = kmeans(X, k, rng);
    for (Eigen::Index i = 0; i < n; ++i) R(i, a[size_t(i)]) = 1;

    std::vector<Component> comps(static_cast<size_t>(k));
    Eigen::MatrixXd logp(n, k);
    double prev = -std::numeric_limits<double>::infinity();
    for (int it = 0; it < params_.gmm_iterations; ++it) {
      // M step.
      for (int j = 0; j < k; ++j) {
        Component& cj = comps[size_t(j)];
        double nk = R.col(j).sum() + 1e-10;
        cj.log_weight = std::log(nk / double(n));
        cj.mean = (R.col(j).transpose() * X).transpose() / nk;
        Eigen::MatrixXd D = X.rowwise() - cj.mean.transpose();
        if (full_) {
          Eigen::MatrixXd S = (D.array().colwise() * R.col(j).array()).matrix().transpose() * D / nk;
          S.diagonal().array() += reg;
          Eigen::LLT<Eigen::MatrixXd> llt(S);
          cj.chol = llt.matrixL();
          double logdet = 2 * cj.chol.diagonal().array().log().sum();
          cj.log_norm = -0.5 * (d * kLog2Pi + logdet);
        } else {
          Eigen::VectorXd var = (D.array().square().colwise() * R.col(j).array()).colwise().sum().transpose() / nk;
          var.array() += reg;
          cj.inv_var = var.cwiseInverse();
          cj.log_norm = -0.5 * (d * kLog2Pi + var.array().log().sum());
        }
      }
      // E step.
      for (Eigen::Index i = 0; i < n; ++i) {
        for (int j = 0; j < k; ++j) {
          const Component& cj = comps[size_t(j)];
          Eigen::VectorXd diff = X.row(i).transpose() - cj.mean;
          double m2 = full_ ? cj.chol.triangularView<Eigen::Lower>().solve(diff).squaredNorm()
                            : diff.array().square().matrix().dot(cj.inv_var);
          logp(i, j) = cj.log_weight + cj.log_norm - 0.5 * m2;
        }
      }
      double ll = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        double l = log_sum_exp(logp.row(i).transpose());
        ll += l;
        R.row(i) = (logp.row(i).array() - l).exp();
      }
      if (std::abs(ll - prev) < 1e-6 * std::abs(ll)) break;
      prev = ll;
    }
    classes_[size_t(c)] = std::move(comps);
  }
}

double GaussianMixtureClassifier::log_likelihood(int c, const Eigen::VectorXf& x) const {
  const auto& comps = classes_[size_t(c)];
  if (comps.empty()) return -std::numeric_limits<double>::infinity();
  double best = -std::numeric_limits<double>::infinity(), acc = 0;
  // Streaming log-sum-exp over the components (no allocation).
  for (const Component& cj : comps) {
    diff_ = x.cast<double>() - cj.mean;
    double m2 = full_ ? cj.chol.triangularView<Eigen::Lower>().solveInPlace(diff_), diff_.squaredNorm()
                      : diff_.array().square().matrix().dot(cj.inv_var);
    double l = cj.log_weight + cj.log_norm - 0.5 * m2;
    if (l > best) {
      acc = acc * std::exp(best - l) + 1.0;
      best = l;
    } else {
      acc += std::exp(l - best);
    }
  }
  return best + std::log(acc);
}

void GaussianMixtureClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const {
  const int nc = int(classes_.size());
  out.scores.resize(nc);
  out.label = -1, out.confidence = 0;
  if (nc == 0) return;
  double best = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < nc; ++c) {
    double l = log_likelihood(c, x) / std::max(1, dims_);
    out.scores(c) = float(l);
    best = std::max(best, l);
  }
  for (int c = 0; c < nc; ++c) out.scores(c) = float(std::exp(double(out.scores(c)) - best));
  out.scores /= out.scores.sum();
  Eigen::Index b;
  out.confidence = out.scores.maxCoeff(&b);
  out.label = int(b);
}

void GaussianMixtureClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = "gmm";
  j["covariance"] = json_io::name(full_ ? Covariance::full : Covariance::diagonal);
  j["dims"] = dims_;
  auto& cls = j["classes"] = nlohmann::json::array();
  for (const auto& comps : classes_) {
    auto arr = nlohmann::json::array();
    for (const Component& cj : comps) {
      nlohmann::json o;
      o["log_weight"] = cj.log_weight;
      o["log_norm"] = cj.log_norm;
      o["mean"] = json_io::matrix(cj.mean);
      if (full_)
        o["chol"] = json_io::matrix(cj.chol);
      else
        o["inv_var"] = json_io::matrix(cj.inv_var);
      arr.push_back(std::move(o));
    }
    cls.push_back(std::move(arr));
  }
}

void GaussianMixtureClassifier::from_json(const nlohmann::json& j) {
  const std::string w = "classifier";
  full_ = json_io::get<Covariance>(j, "covariance", w) == Covariance::full;
  dims_ = json_io::get<int>(j, "dims", w);
  const auto& cls = json_io::field(j, "classes", w);
  if (!cls.is_array()) throw InputError("model file: classifier.classes: expected an array");
  classes_.clear();
  for (size_t c = 0; c < cls.size(); ++c) {
    std::vector<Component> comps;
    for (size_t k = 0; k < cls[c].size(); ++k) {
      const auto& o = cls[c][k];
      const std::string where = w + ".classes[" + std::to_string(c) + "][" + std::to_string(k) + "]";
      Component cj;
      cj.log_weight = json_io::get<double>(o, "log_weight", where);
      cj.log_norm = json_io::get<double>(o, "log_norm", where);
      cj.mean = json_io::read_matrix<Eigen::VectorXd>(o, "mean", where);
      if (full_)
        cj.chol = json_io::read_matrix<Eigen::MatrixXd>(o, "chol", where);
      else
        cj.inv_var = json_io::read_matrix<Eigen::VectorXd>(o, "inv_var", where);
      if (cj.mean.size() != dims_ || (full_ ? cj.chol.rows() != dims_ || cj.chol.cols() != dims_ : cj.inv_var.size() != dims_))
        throw InputError("model file: " + where + ": expected dimension " + std::to_string(dims_));
      comps.push_back(std::move(cj));
    }
    classes_.push_back(std::move(comps));
  }
}

}  // namespace actiond::recognition
