#pragma once
// Kalman filter with a constant-velocity model on the floor: state (x, y, vx, vy), white-noise
// acceleration, position measurements. The person's height is a separate 1-D random walk.
#include "actiond/tracking/params.hpp"

#include <Eigen/Core>

namespace actiond::tracking {

class ConstantVelocityFilter {
 public:
  using Vector4 = Eigen::Vector4d;
  using Matrix4 = Eigen::Matrix4d;

  explicit ConstantVelocityFilter(const KalmanParams& params = {}) : params_(params) {}
  void init(const Eigen::Vector2d& position, double height);
  // Advances by dt seconds (dt <= 0 does nothing).
  void predict(double dt);
  void update(const Eigen::Vector2d& position, double height);

  // The measurement's innovation covariance, for Mahalanobis gating.
  Eigen::Matrix2d innovation_covariance() const;
  double mahalanobis2(const Eigen::Vector2d& position) const;

  Eigen::Vector2d position() const { return x_.head<2>(); }
  Eigen::Vector2d velocity() const { return x_.tail<2>(); }
  double height() const { return h_; }
  const Vector4& state() const { return x_; }
  const Matrix4& covariance() const { return P_; }

 private:
  KalmanParams params_;
  Vector4 x_ = Vector4::Zero();
  Matrix4 P_ = Matrix4::Identity();
  double h_ = 0, h_var_ = 1;
};

}  // namespace actiond::tracking
