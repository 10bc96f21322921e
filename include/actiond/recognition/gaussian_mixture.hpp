#pragma once
// A Gaussian mixture per class (the classifier the thesis planned next, 6.3 and 7.1), fitted by
// EM after PCA, with diagonal or full covariance. Covariances are regularised by adding
// `regularisation` x (the class's mean per-dimension variance) to the diagonal, which keeps EM
// away from collapsed components with few samples. Initialisation: k-means++ seeding with our
// own PRNG (SplitMix64, seed from the params) followed by 10 Lloyd iterations. A class with
// fewer than 3 samples per component gets fewer components.
//
// Scores: equal class priors; the per-class log-likelihood divided by the dimension (so that
// the confidence does not saturate at 1 in 40 dimensions), through a softmax.
#include "actiond/recognition/classifier.hpp"

namespace actiond::recognition {

class GaussianMixtureClassifier : public Classifier {
 public:
  explicit GaussianMixtureClassifier(const ClassifierParams& params) : params_(params) {}
  GaussianMixtureClassifier() = default;

  std::string kind() const override { return "gmm"; }
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  int dims() const override { return dims_; }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

  // Log-density of x under class c's mixture.
  double log_likelihood(int c, const Eigen::VectorXf& x) const;

  struct Component {
    double log_weight = 0;
    Eigen::VectorXd mean;
    Eigen::MatrixXd chol;     // full: lower Cholesky factor L of the covariance
    Eigen::VectorXd inv_var;  // diagonal: 1 / variance
    double log_norm = 0;      // -0.5 (d log 2 pi + log det)
  };

 private:
  ClassifierParams params_;
  bool full_ = false;
  int dims_ = 0;
  std::vector<std::vector<Component>> classes_;
  mutable Eigen::VectorXd diff_;
};

}  // namespace actiond::recognition
