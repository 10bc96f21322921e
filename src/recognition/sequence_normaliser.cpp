#include "actiond/recognition/sequence_normaliser.hpp"

#include <cmath>

namespace actiond::recognition {

void SequenceNormaliser::fit(const Eigen::MatrixXf& X) {
  if (kind != Normalisation::zscore || X.rows() == 0) return;
  mean = X.colwise().mean().transpose();
  Eigen::VectorXf sd = ((X.rowwise() - mean.transpose()).array().square().colwise().sum() /
                        float(std::max<Eigen::Index>(1, X.rows() - 1)))
                           .sqrt()
                           .transpose();
  float floor = 1e-3f * std::max(sd.mean(), 1e-12f);
  inv_std = sd.array().max(floor).inverse();
}

void SequenceNormaliser::apply(Eigen::VectorXf& x) const {
  if (kind == Normalisation::l2) {
    float nrm = x.norm();
    if (nrm > 1e-12f) x /= nrm;
  } else if (kind == Normalisation::zscore && mean.size() == x.size()) {
    x = (x - mean).cwiseProduct(inv_std);
  }
}

void SequenceNormaliser::apply_rows(Eigen::MatrixXf& X) const {
  if (kind == Normalisation::l2) {
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      float nrm = X.row(i).norm();
      if (nrm > 1e-12f) X.row(i) /= nrm;
    }
  } else if (kind == Normalisation::zscore && mean.size() == X.cols()) {
    X = (X.rowwise() - mean.transpose()).array().rowwise() * inv_std.transpose().array();
  }
}

}  // namespace actiond::recognition
