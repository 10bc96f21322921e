#pragma once
// The scores of a linear classifier (lda, svm): g_c = w_c'x + b_c per class, turned into
// probabilities by a softmax (the winner is the largest g_c), and its weights in the model file.
#include "actiond/recognition/classifier.hpp"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

namespace actiond::recognition {

struct LinearScores {
  Eigen::MatrixXf weights;  // features x classes
  Eigen::VectorXf bias;     // per class

  void predict(const Eigen::VectorXf& x, Prediction& out) const;
  void to_json(nlohmann::json& j) const;    // "weights", "bias"
  void from_json(const nlohmann::json& j);  // the same; throws InputError on a wrong shape

 private:
  mutable Eigen::VectorXf g_;  // scratch: no allocation per prediction
};

}  // namespace actiond::recognition
