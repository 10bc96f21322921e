#include "actiond/perception/ground_plane.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace actiond::perception {

namespace {
constexpr float kDegToRad = float(M_PI / 180.0);
}

GroundFrame ground_frame_from_plane(const Plane& plane) {
  const Eigen::Vector3f z = plane.normal.normalized();
  // x: the camera's right projected on the floor (if the camera looks straight down its right
  // is still on the floor; only a camera rolled 90 degrees would need another choice).
  Eigen::Vector3f x = Eigen::Vector3f::UnitX() - z * z.x();
  if (x.norm() < 1e-3f) x = Eigen::Vector3f::UnitZ() - z * z.z();
  x.normalize();
  const Eigen::Vector3f y = z.cross(x);  // forward
  GroundFrame f;
  Eigen::Matrix3f r;
  r.row(0) = x.transpose(), r.row(1) = y.transpose(), r.row(2) = z.transpose();
  f.camera_to_ground.linear() = r;
  // The camera centre (0) maps to (0, 0, height): the origin is its foot on the floor.
  f.camera_to_ground.translation() = Eigen::Vector3f(0, 0, plane.d);
  f.from_plane = true;
  return f;
}

GroundFrame image_up_frame(float camera_height) {
  Plane p;
  p.normal = Eigen::Vector3f(0, -1, 0);
  p.d = camera_height;
  GroundFrame f = ground_frame_from_plane(p);
  f.from_plane = false;
  return f;
}

Plane plane_from_mounting(double height, double tilt_deg) {
  const float t = float(tilt_deg) * kDegToRad;
  Plane p;
  p.normal = Eigen::Vector3f(0, -std::cos(t), -std::sin(t));  // up, seen from a camera pitched down by t
  p.d = float(height);
  return p;
}

bool fit_plane(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& up, Plane& out) {
  if (points.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p.cast<double>();
  mean /= double(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success) return false;
  if (es.eigenvalues()(1) < 1e-9 * std::max(1.0, es.eigenvalues()(2))) return false;  // a line
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (n.dot(up.cast<double>()) < 0) n = -n;
  out.normal = n.cast<float>();
  out.d = float(-n.dot(mean));
  return true;
}

GroundPlane::GroundPlane(const GroundParams& params, uint32_t seed) : params_(params), rng_(seed) {
  seeded_ = params.camera_height > 0;
  seed_ = plane_from_mounting(seeded_ ? params.camera_height : 1.0, params.camera_tilt_deg);
  expected_up_ = seed_.normal;
  cos_max_angle_ = std::cos(float(params.max_angle_deg) * kDegToRad);
  reset();
}

void GroundPlane::reset() {
  plane_ = seed_;
  source_ = seeded_ ? Source::Seed : Source::None;
  estimated_ = false;
  inliers_ = 0;
  frames_since_search_ = 0;
}

bool GroundPlane::plausible(const Plane& p) const {
  return p.normal.dot(expected_up_) >= cos_max_angle_ && p.d >= params_.min_camera_height &&
         p.d <= params_.max_camera_height;
}

int GroundPlane::gather_inliers(const PointCloud& points, const Plane& p, float dist) {
  inlier_points_.clear();
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f q = points.point(i);
    if (std::isfinite(q.z()) && std::abs(p.height(q)) <= dist) inlier_points_.push_back(q);
  }
  return int(inlier_points_.size());
}

bool GroundPlane::ransac(const PointCloud& points, size_t valid, Plane& best, int& best_inliers) {
  // Hypotheses are drawn from, and scored on, an even subsample of at most kScorePoints valid
  // points, copied into contiguous arrays so that the scoring loop vectorises; the winner is
  // refit on all its inliers. 1000 points estimate an inlier fraction to about +-1.5 %.
  constexpr size_t kScorePoints = 1024;
  const size_t step = (valid + kScorePoints - 1) / kScorePoints;
  sample_x_.clear(), sample_y_.clear(), sample_z_.clear();
  for (size_t i = 0, seen = 0; i < points.size(); ++i) {
    if (!std::isfinite(points.z[i])) continue;
    if (seen++ % step == 0)
      sample_x_.push_back(points.x[i]), sample_y_.push_back(points.y[i]), sample_z_.push_back(points.z[i]);
  }
  best_inliers = 0;
  const size_t m = sample_z_.size();
  if (m < 3) return false;
  std::uniform_int_distribution<size_t> pick(0, m - 1);
  const float dist = float(params_.inlier_distance);
  auto sample = [&](size_t k) { return Eigen::Vector3f(sample_x_[k], sample_y_[k], sample_z_[k]); };
  // The standard adaptive stopping rule (Hartley & Zisserman, 4.7.1): stop once a 3-point
  // sample of inliers only has been drawn with probability 0.999, given the best inlier
  // fraction so far; ransac_iterations is the ceiling.
  const double log_miss = std::log(1.0 - 0.999);
  int needed = params_.ransac_iterations;
  for (int it = 0; it < needed; ++it) {
    const Eigen::Vector3f a = sample(pick(rng_)), b = sample(pick(rng_)), c = sample(pick(rng_));
    Eigen::Vector3f n = (b - a).cross(c - a);
    const float len = n.norm();
    if (len < 1e-6f) continue;
    n /= len;
    if (n.dot(expected_up_) < 0) n = -n;
    Plane p{n, -n.dot(a)};
    if (!plausible(p)) continue;  // walls, ceilings, planes through the camera
    const float nx = n.x(), ny = n.y(), nz = n.z(), d = p.d;
    int count = 0;
    for (size_t k = 0; k < m; ++k)
      count += std::abs(nx * sample_x_[k] + ny * sample_y_[k] + nz * sample_z_[k] + d) <= dist;
    // Prefer the lowest of two planes with similar support: a floor, not a table top.
    if (count > best_inliers * 1.1 || (count > best_inliers * 0.9 && p.d > best.d + 2 * dist)) {
      best_inliers = std::max(count, best_inliers);
      best = p;
      const double w = double(best_inliers) / double(m);
      const double miss = 1.0 - w * w * w;  // a sample with an outlier in it
      if (miss <= 0) break;
      needed = std::min(params_.ransac_iterations, int(std::ceil(log_miss / std::log(miss))));
    }
  }
  if (best_inliers == 0) return false;
  // Least squares on all inliers, twice: the inliers of the refit plane are a better set than
  // those of the 3-point hypothesis (the second fit barely moves).
  best_inliers = gather_inliers(points, best, dist);
  for (int fit = 0; fit < 2; ++fit) {
    Plane refined;
    if (!fit_plane(inlier_points_, expected_up_, refined) || !plausible(refined)) break;
    best = refined;
    best_inliers = gather_inliers(points, best, dist);
  }
  return true;
}

bool GroundPlane::update(const PointCloud& points) {
  size_t valid = 0;
  for (size_t i = 0; i < points.size(); ++i) valid += std::isfinite(points.z[i]);
  const int need = std::max(params_.min_inliers, int(params_.min_inlier_fraction * double(valid)));
  const float dist = float(params_.inlier_distance);

  bool searched = false;
  if (!estimated_ || ++frames_since_search_ >= params_.reestimate_interval) {
    frames_since_search_ = 0;
    Plane found;
    int count = 0;
    if (ransac(points, valid, found, count) && count >= need) {
      // Switch to the new plane when it is better supported than the kept one (or there is none).
      const int kept = estimated_ ? gather_inliers(points, plane_, dist) : 0;
      if (!estimated_ || count > kept) {
        plane_ = found, inliers_ = count, estimated_ = true, source_ = Source::Ransac;
        searched = true;
      }
    }
  }
  if (searched) return true;
  if (estimated_) {
    // Refine the kept plane on this frame's inliers when enough agree; otherwise keep it (the
    // floor may be hidden for a moment by people in front of the camera).
    const int count = gather_inliers(points, plane_, dist);
    Plane refined;
    if (count >= need && fit_plane(inlier_points_, expected_up_, refined) && plausible(refined) &&
        refined.normal.dot(plane_.normal) >= std::cos(float(params_.max_step_deg) * kDegToRad) &&
        std::abs(refined.d - plane_.d) <= params_.max_step_height) {
      plane_ = refined;
      inliers_ = count;
    } else {
      inliers_ = count;
    }
    source_ = Source::Refined;
    return true;
  }
  source_ = seeded_ ? Source::Seed : Source::None;
  plane_ = seed_;
  inliers_ = 0;
  return found();
}

}  // namespace actiond::perception
