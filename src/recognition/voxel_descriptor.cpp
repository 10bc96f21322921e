#include "actiond/recognition/voxel_descriptor.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace actiond::recognition {

VoxelDescriptor::VoxelDescriptor(const DescriptorParams& params) : params_(params), maps_(params) {
  params_.nx = std::max(1, params_.nx), params_.ny = std::max(1, params_.ny), params_.nz = std::max(1, params_.nz);
}

namespace {

// Least-squares velocity gradient over points [first, last) of `idx`: fills J (dv_i/dx_j).
// Returns false when there are too few points or they span less than a plane in 3D.
bool fit_gradient(const std::vector<Eigen::Vector3f>& p, const std::vector<Eigen::Vector3f>& v,
                  const int* idx, int count, int min_points, Eigen::Matrix3f& J) {
  if (count < min_points) return false;
  Eigen::Vector3f mp = Eigen::Vector3f::Zero(), mv = Eigen::Vector3f::Zero();
  for (int k = 0; k < count; ++k) mp += p[idx[k]], mv += v[idx[k]];
  mp /= float(count), mv /= float(count);
  Eigen::Matrix3f A = Eigen::Matrix3f::Zero(), B = Eigen::Matrix3f::Zero();
  for (int k = 0; k < count; ++k) {
    Eigen::Vector3f dp = p[idx[k]] - mp, dv = v[idx[k]] - mv;
    A += dp * dp.transpose();
    B += dp * dv.transpose();
  }
  // A person's surface is nearly 2-D inside a cell: a small ridge term keeps the normal
  // direction's derivative at zero instead of exploding (scaled to the spread).
  float ridge = 1e-3f * A.trace() + 1e-9f;
  A += ridge * Eigen::Matrix3f::Identity();
  Eigen::LDLT<Eigen::Matrix3f> ldlt(A);
  if (ldlt.info() != Eigen::Success) return false;
  Eigen::Matrix3f X = ldlt.solve(B);  // X(j, i) = dv_i / dx_j
  if (!X.allFinite()) return false;
  J = X.transpose();
  return true;
}

}  // namespace

void VoxelDescriptor::cell_kinematics(int first, int last, const Eigen::Vector3f& lo,
                                      const Eigen::Vector3f& size, float* out) const {
  // out: [vx vy vz | div min max mean | curl_x min max mean | curl_y ... | curl_z ...]
  const int* idx = order_.data();
  Eigen::Vector3f mv = Eigen::Vector3f::Zero();
  int nd = 0;
  for (int k = first; k < last; ++k)
    if (def_[idx[k]]) mv += v_[idx[k]], ++nd;
  if (nd == 0) return;  // zeros
  mv /= float(nd);
  out[0] = mv.x(), out[1] = mv.y(), out[2] = mv.z();

  // Counting sort of the cell's defined points by octant of the cell.
  int oct_count[8] = {0};
  const Eigen::Vector3f mid = lo + 0.5f * size;
  std::vector<int>& o = oct_idx_;
  std::vector<int>& code = oct_code_;
  o.resize(size_t(nd)), code.resize(size_t(nd));
  int n = 0;
  for (int k = first; k < last; ++k) {
    int i = idx[k];
    if (!def_[i]) continue;
    const Eigen::Vector3f& q = p_[i];
    int c = (q.x() > mid.x()) | ((q.y() > mid.y()) << 1) | ((q.z() > mid.z()) << 2);
    code[n++] = c;
    oct_count[c]++;
  }
  int oct_start[9] = {0};
  for (int c = 0; c < 8; ++c) oct_start[c + 1] = oct_start[c] + oct_count[c];
  int fill[8];
  std::copy(oct_start, oct_start + 8, fill);
  n = 0;
  for (int k = first; k < last; ++k) {
    int i = idx[k];
    if (!def_[i]) continue;
    o[fill[code[n++]]++] = i;
  }

  float mn[4], mx[4], sum[4];
  std::fill(mn, mn + 4, std::numeric_limits<float>::infinity());
  std::fill(mx, mx + 4, -std::numeric_limits<float>::infinity());
  std::fill(sum, sum + 4, 0.f);
  int fits = 0;
  auto add = [&](const Eigen::Matrix3f& J) {
    float val[4] = {J(0, 0) + J(1, 1) + J(2, 2), J(2, 1) - J(1, 2), J(0, 2) - J(2, 0), J(1, 0) - J(0, 1)};
    for (int q = 0; q < 4; ++q) mn[q] = std::min(mn[q], val[q]), mx[q] = std::max(mx[q], val[q]), sum[q] += val[q];
    ++fits;
  };
  Eigen::Matrix3f J;
  for (int c = 0; c < 8; ++c)
    if (fit_gradient(p_, v_, o.data() + oct_start[c], oct_count[c], params_.min_kinematic_points, J)) add(J);
  if (fits == 0 && fit_gradient(p_, v_, o.data(), nd, params_.min_kinematic_points, J)) add(J);
  if (fits == 0) return;  // velocity only, derivatives zero
  for (int q = 0; q < 4; ++q) {
    out[3 + 3 * q] = mn[q];
    out[4 + 3 * q] = mx[q];
    out[5 + 3 * q] = sum[q] / float(fits);
  }
}

void VoxelDescriptor::reserve(size_t points) {
  p_.reserve(points), v_.reserve(points), def_.reserve(points), cell_.reserve(points), order_.reserve(points);
  oct_idx_.reserve(points), oct_code_.reserve(points), scratch_.reserve(points);
  const size_t nc = size_t(params_.nx) * size_t(params_.ny) * size_t(params_.nz);
  start_.reserve(nc + 1), fill_.reserve(nc + 1);
  if (params_.features == Features::dmm) maps_.reserve(points);
}

bool VoxelDescriptor::compute(const flow::FlowCloud& cloud, float* out) {
  const int nc = cells(), vpc = values_per_cell(), total = size();
  std::fill(out, out + total, 0.f);
  const PointCloud& pc = cloud.points;
  const size_t n_all = cloud.size();
  const bool has_v = cloud.vx.size() == n_all && cloud.defined.size() == n_all;

  // A person's cloud grows as they walk up to the camera: growing to each new size would
  // allocate at every new largest cloud (issue #9).
  if (p_.capacity() < n_all) reserve(n_all + n_all / 2);
  // Valid points and the horizontal centroid.
  p_.clear(), v_.clear(), def_.clear();
  double sx = 0, sy = 0;
  for (size_t i = 0; i < n_all; ++i) {
    if (!std::isfinite(pc.x[i]) || !std::isfinite(pc.y[i]) || !std::isfinite(pc.z[i])) continue;
    p_.emplace_back(pc.x[i], pc.y[i], pc.z[i]);
    bool d = has_v && cloud.defined[i] && std::isfinite(cloud.vx[i]) && std::isfinite(cloud.vy[i]) &&
             std::isfinite(cloud.vz[i]);
    v_.emplace_back(d ? Eigen::Vector3f(cloud.vx[i], cloud.vy[i], cloud.vz[i]) : Eigen::Vector3f::Zero());
    def_.push_back(d ? 1 : 0);
    sx += pc.x[i], sy += pc.y[i];
  }
  const int n = int(p_.size());
  if (n < params_.min_points) return false;
  const float cx = float(sx / n), cy = float(sy / n);

  // Facing (see the header): horizontal principal axes, sign from the visible bulge.
  Eigen::Vector2f fwd(0.f, 1.f);
  if (params_.facing == Facing::cloud) {
    double sxx = 0, sxy = 0, syy = 0;
    for (const auto& q : p_) {
      double dx = q.x() - cx, dy = q.y() - cy;
      sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
    }
    Eigen::Matrix2d C;
    C << sxx, sxy, sxy, syy;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    double l0 = es.eigenvalues()(0), l1 = es.eigenvalues()(1);  // ascending
    if (l1 > 1.2 * l0 + 1e-12) {
      Eigen::Vector2d major = es.eigenvectors().col(1);
      Eigen::Vector2d f(-major.y(), major.x());
      // Regress the forward offset s on the squared lateral offset u^2.
      double su2 = 0, ss = 0, su2s = 0, su4 = 0;
      for (const auto& q : p_) {
        double dx = q.x() - cx, dy = q.y() - cy;
        double u = dx * major.x() + dy * major.y(), s = dx * f.x() + dy * f.y();
        su2 += u * u, ss += s, su2s += u * u * s, su4 += u * u * u * u;
      }
      double cov = su2s / n - (su2 / n) * (ss / n), var = su4 / n - (su2 / n) * (su2 / n);
      double slope = var > 0 ? cov / var : 0;
      if (slope > 0) f = -f;
      float yaw = float(std::atan2(f.y(), f.x()));
      // A weak bulge cannot decide the sign: stay near the previous facing.
      if (have_yaw_ && std::abs(slope) * std::sqrt(std::max(var, 0.0)) < 1e-3) {
        float d = std::remainder(yaw - yaw_, float(2 * M_PI));
        if (std::abs(d) > float(M_PI / 2)) yaw = std::remainder(yaw + float(M_PI), float(2 * M_PI));
      }
      yaw_ = yaw, have_yaw_ = true;
    }
    if (have_yaw_) fwd = Eigen::Vector2f(std::cos(yaw_), std::sin(yaw_));
  } else {
    yaw_ = float(M_PI / 2);
  }
  if (params_.turn_deg != 0) {
    const float a = float(params_.turn_deg * M_PI / 180), c = std::cos(a), s = std::sin(a);
    fwd = Eigen::Vector2f(c * fwd.x() - s * fwd.y(), s * fwd.x() + c * fwd.y());
  }
  if (params_.features == Features::dmm) return maps_.compute(cloud, fwd, out);
  // Person frame: x lateral = forward x up, y forward, z up.
  const Eigen::Vector2f lat(fwd.y(), -fwd.x());
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin, ax = 0, ay = 0;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f q = p_[i];
    float dx = q.x() - cx, dy = q.y() - cy;
    p_[i] = {dx * lat.x() + dy * lat.y(), dx * fwd.x() + dy * fwd.y(), q.z()};
    const Eigen::Vector3f w = v_[i];
    v_[i] = {w.x() * lat.x() + w.y() * lat.y(), w.x() * fwd.x() + w.y() * fwd.y(), w.z()};
    ax = std::max(ax, std::abs(p_[i].x())), ay = std::max(ay, std::abs(p_[i].y()));
    zmin = std::min(zmin, q.z()), zmax = std::max(zmax, q.z());
  }
  // Centred bounds (thesis 6.1.1), a hair larger so the extreme points fall inside.
  const Eigen::Vector3f lo(-ax * 1.0001f - 1e-4f, -ay * 1.0001f - 1e-4f, zmin - 1e-4f);
  const Eigen::Vector3f hi(ax * 1.0001f + 1e-4f, ay * 1.0001f + 1e-4f, zmax + 1e-4f);
  const Eigen::Vector3f cell_size = (hi - lo).cwiseQuotient(Eigen::Vector3f(params_.nx, params_.ny, params_.nz));

  // Cell of each point, then a counting sort by cell.
  cell_.resize(size_t(n));
  start_.assign(size_t(nc) + 1, 0);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f r = (p_[i] - lo).cwiseQuotient(cell_size);
    int ix = std::clamp(int(r.x()), 0, params_.nx - 1), iy = std::clamp(int(r.y()), 0, params_.ny - 1),
        iz = std::clamp(int(r.z()), 0, params_.nz - 1);
    int c = (iz * params_.ny + iy) * params_.nx + ix;
    cell_[i] = c;
    start_[c + 1]++;
  }
  for (int c = 0; c < nc; ++c) start_[c + 1] += start_[c];
  order_.resize(size_t(n));
  {
    std::vector<int>& fill = fill_;
    fill.assign(start_.begin(), start_.end() - 1);
    for (int i = 0; i < n; ++i) order_[fill[cell_[i]]++] = i;
  }

  for (int c = 0; c < nc; ++c) {
    const int first = start_[c], last = start_[c + 1];
    float* o = out + size_t(c) * vpc;
    if (params_.occupancy) out[nc * vpc + c] = float(params_.occupancy_weight * (last - first) / n);
    if (first == last) continue;
    if (params_.features == Features::kinematic) {
      int iz = c / (params_.nx * params_.ny), iy = (c / params_.nx) % params_.ny, ix = c % params_.nx;
      Eigen::Vector3f clo = lo + Eigen::Vector3f(ix, iy, iz).cwiseProduct(cell_size);
      cell_kinematics(first, last, clo, cell_size, o);
    } else if (params_.features == Features::median) {
      auto& s = scratch_;
      for (int a = 0; a < 3; ++a) {
        s.clear();
        for (int k = first; k < last; ++k)
          if (def_[order_[k]]) s.push_back(v_[order_[k]][a]);
        if (s.empty()) break;
        auto mid = s.begin() + s.size() / 2;
        std::nth_element(s.begin(), mid, s.end());
        float med = *mid;
        if (s.size() % 2 == 0) med = 0.5f * (med + *std::max_element(s.begin(), mid));
        o[a] = med;
      }
    } else {  // mean
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      int nd = 0;
      for (int k = first; k < last; ++k)
        if (def_[order_[k]]) sum += v_[order_[k]], ++nd;
      if (nd) o[0] = sum.x() / nd, o[1] = sum.y() / nd, o[2] = sum.z() / nd;
    }
  }
  return true;
}

}  // namespace actiond::recognition
