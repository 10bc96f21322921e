#pragma once
// Linear discriminant analysis: one Gaussian per class with a covariance shared by all classes
// (the pooled within-class scatter), fitted after PCA. Beyond the thesis's nearest neighbour
// (6.2.3): with a few hundred training sequences in hundreds of dimensions, a shared covariance
// is what the data can estimate, and the decision is linear, so a prediction is one
// matrix-vector product. The covariance is shrunk towards a multiple of the identity,
// S -> (1 - s) S + s (tr S / d) I (Ledoit-Wolf style, s = lda_shrinkage), which keeps it
// invertible when the dimension approaches the number of samples.
//
// Scores: equal class priors; the discriminants g_c = mu_c' S^-1 x - mu_c' S^-1 mu_c / 2 are
// class log-likelihoods up to a common constant, through a softmax (the posterior under the
// model).
#include "actiond/recognition/classifier.hpp"
#include "actiond/recognition/linear_scores.hpp"

namespace actiond::recognition {

class LinearDiscriminantClassifier : public Classifier {
 public:
  explicit LinearDiscriminantClassifier(double shrinkage = 0.2) : shrinkage_(shrinkage) {}

  std::string kind() const override { return "lda"; }
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  int dims() const override { return int(linear_.weights.rows()); }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

 private:
  double shrinkage_;
  LinearScores linear_;  // weights S^-1 mu_c per class; bias -mu_c' S^-1 mu_c / 2
};

}  // namespace actiond::recognition
