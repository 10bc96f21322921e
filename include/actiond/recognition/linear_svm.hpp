#pragma once
// Linear support vector machines, one per class against the rest (the classifier of the DMM-HOG
// paper, Yang, Zhang and Tian 2012), fitted after normalisation and PCA. Each machine minimises
// |w|^2 / 2 + C sum_i max(0, 1 - y_i (w'x_i + b)) by dual coordinate descent (Hsieh et al. 2008,
// the LIBLINEAR solver): one pass visits every sample in a shuffled order and moves its dual
// variable alpha_i in [0, C] to the optimum of its coordinate, keeping w = sum_i alpha_i y_i x_i
// up to date, so a pass costs one dot product per sample. The bias is a constant feature
// (regularised with w, as in LIBLINEAR; at the samples' RMS norm rather than 1). Passes stop when no dual variable moves by more than
// the tolerance, or after svm_iterations passes.
//
// Scores: the decision values w_c'x + b_c through a softmax (a margin of 1 is worth a factor e);
// the winner is the largest decision value.
#include "actiond/recognition/classifier.hpp"
#include "actiond/recognition/linear_scores.hpp"

namespace actiond::recognition {

class LinearSvmClassifier : public Classifier {
 public:
  explicit LinearSvmClassifier(double c = 1.0, int iterations = 200, int seed = 1)
      : c_(c), iterations_(iterations), seed_(seed) {}

  std::string kind() const override { return "svm"; }
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  int dims() const override { return int(linear_.weights.rows()); }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

 private:
  double c_;
  int iterations_, seed_;
  LinearScores linear_;  // w_c per class, b_c
};

}  // namespace actiond::recognition
