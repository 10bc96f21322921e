#include "actiond/tracking/constant_velocity_filter.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>  // inverse() of the 2x2 innovation covariance

namespace actiond::tracking {

void ConstantVelocityFilter::init(const Eigen::Vector2d& position, double height) {
  x_ << position, 0, 0;
  const double pm = params_.measurement_std * params_.measurement_std;
  const double pv = params_.initial_velocity_std * params_.initial_velocity_std;
  P_ = Eigen::Vector4d(pm, pm, pv, pv).asDiagonal();
  h_ = height;
  h_var_ = params_.height_measurement_std * params_.height_measurement_std;
}

void ConstantVelocityFilter::predict(double dt) {
  if (!(dt > 0)) return;
  Matrix4 F = Matrix4::Identity();
  F(0, 2) = F(1, 3) = dt;
  // Discrete white-noise acceleration: G = (dt^2 / 2, dt) per axis, Q = G G^T sigma_a^2.
  const double q = params_.acceleration_std * params_.acceleration_std;
  const double a = dt * dt * dt * dt / 4 * q, b = dt * dt * dt / 2 * q, c = dt * dt * q;
  Matrix4 Q = Matrix4::Zero();
  Q(0, 0) = Q(1, 1) = a;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = b;
  Q(2, 2) = Q(3, 3) = c;
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + Q;
  h_var_ += params_.height_rate_std * params_.height_rate_std * dt * dt;
}

Eigen::Matrix2d ConstantVelocityFilter::innovation_covariance() const {
  const double r = params_.measurement_std * params_.measurement_std;
  return P_.topLeftCorner<2, 2>() + r * Eigen::Matrix2d::Identity();
}

double ConstantVelocityFilter::mahalanobis2(const Eigen::Vector2d& position) const {
  const Eigen::Vector2d e = position - x_.head<2>();
  return e.dot(innovation_covariance().ldlt().solve(e));
}

void ConstantVelocityFilter::update(const Eigen::Vector2d& position, double height) {
  const Eigen::Matrix2d S = innovation_covariance();
  const Eigen::Matrix<double, 4, 2> K = P_.leftCols<2>() * S.inverse();  // P H^T S^-1
  x_ += K * (position - x_.head<2>());
  P_ = (Matrix4::Identity() - K * Eigen::Matrix<double, 2, 4>::Identity()) * P_;
  P_ = 0.5 * (P_ + P_.transpose());  // keep it symmetric
  const double rh = params_.height_measurement_std * params_.height_measurement_std;
  const double kh = h_var_ / (h_var_ + rh);
  h_ += kh * (height - h_);
  h_var_ *= 1 - kh;
}

}  // namespace actiond::tracking
