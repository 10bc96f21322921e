#pragma once
// Collaborative representation classifier with l2-regularised codes (CRC-RLS; Zhang, Yang and
// Feng 2011; used on depth motion maps by Chen, Liu and Kehtarnavaz 2013), after normalisation
// and PCA. The query x is coded over ALL training samples at once, the columns of A (each
// scaled to unit length): alpha = argmin |x - A alpha|^2 + lambda |alpha|^2
// = A' (A A' + lambda I)^-1 x, and the class whose samples reconstruct x best wins:
// r_c = |x - A_c alpha_c| / |alpha_c|. Unlike nearest neighbours, samples of one class
// combine to explain a query that none of them matches alone (an action done by a new person).
//
// Cost: the d x d system is solved once at fit time (d = PCA dimensions); a query costs two
// products with the n x d training matrix (n samples), about 4 n d flops.
// Scores: softmax of -(r_c / r_min - 1) / kTemperature (relative residuals; 0.1: a class whose
// residual is 10 % above the best has e^-1 of its weight).
#include "actiond/recognition/classifier.hpp"

namespace actiond::recognition {

class CollaborativeRepresentationClassifier : public Classifier {
 public:
  static constexpr float kTemperature = 0.1f;
  explicit CollaborativeRepresentationClassifier(double lambda = 0.01) : lambda_(lambda) {}

  std::string kind() const override { return "crc"; }
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  int dims() const override { return int(samples_.cols()); }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

 private:
  void prepare();  // the projection from samples_ and lambda_

  double lambda_;
  int classes_ = 0;
  Eigen::MatrixXf samples_;    // n x d, unit rows, sorted by class
  std::vector<int> start_;     // rows of class c: [start_[c], start_[c + 1])
  Eigen::MatrixXf projection_;  // n x d: A' (A A' + lambda I)^-1
  mutable Eigen::VectorXf u_, alpha_, dots_, recon_, r_;
};

}  // namespace actiond::recognition
