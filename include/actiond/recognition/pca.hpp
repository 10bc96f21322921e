#pragma once
// Principal Component Analysis of training sequences (thesis 6.2.2 and 7.1 planned it to keep
// "only the useful dimensions"). Computed with a randomised range finder (Halko et al. 2011,
// power iterations, seeded) so that its cost grows linearly with the dimension: a kinematic
// 3x3x4 grid over 10 frames has 5760 dimensions.
#include <Eigen/Core>

namespace actiond::recognition {

struct Pca {
  Eigen::VectorXf mean;        // D
  Eigen::MatrixXf components;  // k x D, orthonormal rows, by decreasing variance
  Eigen::VectorXf variances;   // k
  float total_variance = 0;
  Eigen::VectorXf projected_mean;  // components * mean, so projection needs no temporary

  bool enabled() const { return components.rows() > 0; }
  int dims() const { return int(components.rows()); }
  // Rows of X are samples. Keeps the fewest components reaching `variance_fraction` of the total,
  // at most max_components (and at most the samples' rank).
  void fit(const Eigen::MatrixXf& X, double variance_fraction, int max_components, uint64_t seed = 1);
  // Recomputes projected_mean (after loading mean and components).
  void prepare() { projected_mean = components * mean; }
  void project(const Eigen::VectorXf& x, Eigen::VectorXf& out) const;
  // Each column of X (D x V): Z is k x V. The V columns cost little more than one (below).
  void project_columns(const Eigen::MatrixXf& X, Eigen::MatrixXf& Z) const;
  // The same for `cols` columns of X (d rows each) into Z (components rows each), column-major,
  // in caller-owned storage.
  void project_columns(const float* X, int cols, float* Z) const;
  Eigen::MatrixXf project_rows(const Eigen::MatrixXf& X) const;
};

}  // namespace actiond::recognition
