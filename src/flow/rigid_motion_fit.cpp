#include "actiond/flow/rigid_motion_fit.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace actiond::flow {

namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& q) {
  Eigen::Matrix3d s;
  s << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
  return s;
}
}  // namespace

RigidMotion fit_rigid_motion(const FlowCloud& flow) {
  RigidMotion m;
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_v = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < flow.size(); ++i)
    if (flow.defined[i]) sum_p += flow.points.point(i).cast<double>(), sum_v += flow.velocity(i).cast<double>(), ++m.points;
  if (m.points == 0) return m;
  m.c = sum_p / double(m.points);
  m.t = sum_v / double(m.points);
  // v_i = w x q_i + t = -[q_i]x w + t with q_i = p_i - c. Centring decouples t (the mean
  // velocity) from w: normal equations sum [q]x^T [q]x w = -sum [q]x^T (v - t).
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < flow.size(); ++i) {
    if (!flow.defined[i]) continue;
    const Eigen::Matrix3d a = -skew(flow.points.point(i).cast<double>() - m.c);
    ata += a.transpose() * a;
    atb += a.transpose() * (flow.velocity(i).cast<double>() - m.t);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(ata);
  // A spread of points along a line (or a single point) leaves rotation about that line unknown.
  if (m.points >= 3 && es.eigenvalues()(0) > 1e-9 * std::max(1.0, es.eigenvalues()(2)))
    m.w = ata.ldlt().solve(atb);
  double res = 0, speed = 0;
  for (size_t i = 0; i < flow.size(); ++i) {
    if (!flow.defined[i]) continue;
    const Eigen::Vector3d q = flow.points.point(i).cast<double>() - m.c, v = flow.velocity(i).cast<double>();
    res += (v - (m.w.cross(q) + m.t)).squaredNorm();
    speed += v.squaredNorm();
  }
  m.rms_residual = std::sqrt(res / double(m.points));
  m.rms_speed = std::sqrt(speed / double(m.points));
  return m;
}

}  // namespace actiond::flow
