#pragma once
// Normalisation of a whole sequence vector (thesis 6.2.2 step 3: "normalising the final
// descriptors in order to reduce the presence of noisy data"; the thesis does not say how).
// - "l2": the vector divided by its Euclidean norm (scale-free: a faint and a strong version of
//   the same motion match; a still person's near-zero flow is then dominated by occupancy);
// - "zscore" (default): per dimension, minus the training mean, divided by the training
//   standard deviation (floored at 1e-3 of the mean deviation so dead dimensions stay quiet);
// - "none".
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace actiond::recognition {

struct SequenceNormaliser {
  Normalisation kind = Normalisation::zscore;
  Eigen::VectorXf mean, inv_std;  // zscore only

  // Rows of `X` are training sequences (raw).
  void fit(const Eigen::MatrixXf& X);
  void apply(Eigen::VectorXf& x) const;
  void apply_rows(Eigen::MatrixXf& X) const;
};

}  // namespace actiond::recognition
