#pragma once
// One interface for every classifier of sequences (after normalisation and PCA): a label, a
// confidence in [0, 1] and a score per class (scores sum to 1; the confidence is the winner's).
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace actiond::recognition {

struct Prediction {
  int label = -1;  // index into the model's classes; -1 = none
  float confidence = 0.f;
  Eigen::VectorXf scores;  // one per class
};

class Classifier {
 public:
  virtual ~Classifier() = default;
  virtual std::string kind() const = 0;
  // Rows of X are samples, y their class in [0, classes).
  virtual void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) = 0;
  // Not thread-safe: reuses internal buffers so that a prediction allocates nothing.
  virtual void predict(const Eigen::VectorXf& x, Prediction& out) const = 0;
  // The `cols` columns of Z (dims() rows each, column-major) into out[0 .. cols); the default
  // classifies them one by one, a classifier that streams a large matrix per query overrides it
  // with one pass for all (several tracks and views of a frame).
  virtual void predict_columns(const float* Z, int cols, std::span<Prediction> out) const;
  // Before fit: the widths of the feature vector's consecutive blocks (ActionModel::feature_blocks,
  // given when no PCA mixes them), for a classifier that compares them one by one (kelm with
  // kelm_kernel = "blocks", which refuses to fit without them); the others ignore it.
  virtual void set_blocks(const std::vector<int>& /*widths*/) {}
  // The block widths a fitted or loaded classifier compares one by one (empty: not block-wise).
  virtual std::vector<int> blocks() const { return {}; }
  virtual int dims() const = 0;
  virtual void to_json(nlohmann::json& j) const = 0;
  // Throws InputError naming the field when `j` is malformed.
  virtual void from_json(const nlohmann::json& j) = 0;

 private:
  mutable Eigen::VectorXf column_;  // predict_columns' default: one column at a time
};

// The Prediction of per-class values g, the largest winning: scores are the softmax of
// g / temperature. No allocation once out.scores has the size (lda, svm, kelm).
void softmax_prediction(const Eigen::VectorXf& g, float temperature, Prediction& out);

std::unique_ptr<Classifier> make_classifier(const ClassifierParams& params);
// The classifier a model file's "classifier" object describes (by its "kind").
std::unique_ptr<Classifier> classifier_from_json(const nlohmann::json& j);

}  // namespace actiond::recognition
