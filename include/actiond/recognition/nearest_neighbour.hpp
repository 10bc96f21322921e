#pragma once
// Nearest-neighbour classifiers (thesis 6.2.2): 1-NN (k = 1) and distance-weighted k-NN, with
// the Euclidean or the Mahalanobis distance.
//
// Mahalanobis differs from the thesis on purpose: the thesis inverted the full covariance of the
// raw 10-frame vectors per query, which was so slow that recordings had to be replayed slowly
// (thesis 6.3). Here the pooled within-class covariance is computed once at training, after PCA
// (a few dozen dimensions), shrunk towards a scaled identity, and its inverse Cholesky factor W
// whitens the training samples once; a query is whitened with one small matrix product and the
// Mahalanobis distance is then the Euclidean distance in the whitened space.
//
// Scores: with k = 1, per class c the distance d_c to its nearest sample gives
// s_c ~ exp(-(d_c^2 - d_min^2) / (2 tau^2)); with k > 1 each of the k nearest samples votes
// 1 / (d + 0.01 tau) for its class. tau is the median nearest-neighbour distance among the
// training samples (leave-one-out, on up to 500 of them), stored in the model.
#include "actiond/recognition/classifier.hpp"

namespace actiond::recognition {

class NearestNeighbourClassifier : public Classifier {
 public:
  NearestNeighbourClassifier(int k, Metric metric, double shrinkage) : k_(k), metric_(metric), shrinkage_(shrinkage) {}
  NearestNeighbourClassifier() = default;

  std::string kind() const override { return k_ == 1 ? "nn" : "knn"; }
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  int dims() const override { return int(samples_.cols()); }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

  Metric metric() const { return metric_; }
  float tau() const { return tau_; }
  int samples() const { return int(samples_.rows()); }

 private:
  int k_ = 1;
  Metric metric_ = Metric::euclidean;
  double shrinkage_ = 0.2;
  int classes_ = 0;
  Eigen::MatrixXf whiten_;   // d x d (Mahalanobis) or empty (Euclidean)
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> samples_;  // N x d, whitened
  Eigen::VectorXf sq_norms_;  // |sample|^2
  std::vector<int> labels_;
  float tau_ = 1.f;
  mutable Eigen::VectorXf z_, dist_;
  mutable std::vector<int> order_;
};

}  // namespace actiond::recognition
