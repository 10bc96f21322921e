#include "actiond/recognition/linear_scores.hpp"

#include "json_matrix.hpp"

#include <string>

namespace actiond::recognition {

void LinearScores::predict(const Eigen::VectorXf& x, Prediction& out) const {
  g_.noalias() = weights.transpose() * x;
  g_ += bias;
  softmax_prediction(g_, 1.f, out);
}

void LinearScores::to_json(nlohmann::json& j) const {
  j["weights"] = json_io::matrix(weights);
  j["bias"] = json_io::matrix(bias);
}

void LinearScores::from_json(const nlohmann::json& j) {
  const std::string w = "classifier";
  weights = json_io::read_matrix<Eigen::MatrixXf>(j, "weights", w);
  bias = json_io::read_matrix<Eigen::VectorXf>(j, "bias", w);
  if (bias.size() != weights.cols())
    throw InputError("model file: classifier.bias: expected " + std::to_string(weights.cols()) + " values");
}

}  // namespace actiond::recognition
