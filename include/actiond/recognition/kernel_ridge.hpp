#pragma once
// Kernel ridge regression onto the classes ("kelm": the kernel extreme learning machine of Huang
// et al. 2012, which Chen, Jafari and Kehtarnavaz 2015 put on depth motion maps), after
// normalisation and PCA. With the Gaussian kernel k(a, b) = exp(-gamma |a - b|^2) over the n
// training samples, the outputs for x are g(x) = k(x, X) (K + I / C)^-1 T, where T holds +1 for
// a sample's class and -1 for the others: one regression per class, solved together. Unlike the
// linear classifiers, a class may occupy several separate regions (an action done in two styles
// by the training people).
//
// gamma = kelm_gamma / (the mean squared distance between training samples), so that the
// setting does not depend on the features' scale. Cost: the n x n system once at fit time; a
// query costs n distances (n d flops) and an n x classes product.
// Scores: softmax of g / kTemperature (g near +1 for the winner, -1 for the rest).
#include "actiond/recognition/classifier.hpp"

namespace actiond::recognition {

class KernelRidgeClassifier : public Classifier {
 public:
  static constexpr float kTemperature = 0.1f;
  explicit KernelRidgeClassifier(double c = 100.0, double gamma = 1.0) : c_(c), gamma_scale_(gamma) {}

  std::string kind() const override { return "kelm"; }
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  void predict_columns(const float* Z, int cols, std::span<Prediction> out) const override;
  int dims() const override { return int(samples_.cols()); }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

 private:
  double c_, gamma_scale_;
  float gamma_ = 1.f;           // of the kernel, from gamma_scale_ at fit time
  Eigen::MatrixXf samples_;     // n x d
  Eigen::VectorXf sq_norms_;    // |x_i|^2
  Eigen::MatrixXf alpha_;       // n x classes: (K + I / C)^-1 T
  mutable Eigen::VectorXf g_;
  mutable std::vector<float> kernels_;  // predict_columns: n x cols, grown only (no allocation per frame)
};

}  // namespace actiond::recognition
