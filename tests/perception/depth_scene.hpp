#pragma once
// A small ray caster for perception and tracking tests and for `actiond-bench detect`: a floor
// seen by a camera at a known height and tilt, plus boxes, vertical cylinders, spheres and
// person-like shapes (legs, torso, arms, head) in the ground frame, rendered to a depth and
// colour Frame with Kinect-like depth noise and per-pixel instance ids. Header-only on purpose:
// tests of two modules and a tool share it, none of them links the sim module.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace actiond::test {

struct Rgb {
  uint8_t r = 128, g = 128, b = 128;
};

class DepthScene {
 public:
  enum class Kind { Box, Cylinder, Sphere };
  struct Shape {
    Kind kind;
    Eigen::Vector3f lo, hi;  // box corners; cylinder: (cx, cy, z0), (-, -, z1); sphere: centre
    float radius = 0;
    Rgb color;
    uint16_t instance = 0;
  };

  DepthScene(const CameraIntrinsics& k, float camera_height, float tilt_deg) : k_(k), height_(camera_height) {
    const float t = tilt_deg * float(M_PI / 180.0);
    const Eigen::Vector3f up(0, -std::cos(t), -std::sin(t));  // camera frame
    const Eigen::Vector3f x = Eigen::Vector3f::UnitX();
    const Eigen::Vector3f y = up.cross(x);
    Eigen::Matrix3f r;
    r.row(0) = x.transpose(), r.row(1) = y.transpose(), r.row(2) = up.transpose();
    to_ground_.linear() = r;
    to_ground_.translation() = Eigen::Vector3f(0, 0, camera_height);
  }
  const Eigen::Isometry3f& camera_to_ground() const { return to_ground_; }
  const CameraIntrinsics& intrinsics() const { return k_; }
  float camera_height() const { return height_; }
  bool floor = true;
  Rgb floor_color{110, 100, 90};

  void add_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Rgb c, uint16_t inst = 0) {
    shapes_.push_back({Kind::Box, lo, hi, 0, c, inst});
  }
  void add_cylinder(float cx, float cy, float z0, float z1, float r, Rgb c, uint16_t inst = 0) {
    shapes_.push_back({Kind::Cylinder, {cx, cy, z0}, {cx, cy, z1}, r, c, inst});
  }
  void add_sphere(const Eigen::Vector3f& centre, float r, Rgb c, uint16_t inst = 0) {
    shapes_.push_back({Kind::Sphere, centre, centre, r, c, inst});
  }
  // A standing person of height h at floor position (x, y), shoulders along angle `facing` + 90 deg.
  void add_person(float x, float y, float h, float facing, Rgb shirt, Rgb trousers, uint16_t inst) {
    const Eigen::Vector2f side(-std::sin(facing), std::cos(facing));
    const Rgb skin{220, 180, 150};
    const float s = h / 1.75f;
    for (float k : {-1.0f, 1.0f}) {
      const Eigen::Vector2f leg = Eigen::Vector2f(x, y) + k * 0.1f * s * side;
      add_cylinder(leg.x(), leg.y(), 0.0f, 0.84f * s, 0.075f * s, trousers, inst);
      const Eigen::Vector2f arm = Eigen::Vector2f(x, y) + k * 0.24f * s * side;
      add_cylinder(arm.x(), arm.y(), 0.8f * s, 1.44f * s, 0.045f * s, shirt, inst);
    }
    add_cylinder(x, y, 0.84f * s, 1.46f * s, 0.18f * s, shirt, inst);
    add_cylinder(x, y, 1.46f * s, 1.55f * s, 0.06f * s, skin, inst);
    add_sphere({x, y, h - 0.11f * s}, 0.11f * s, skin, inst);
  }
  // A person seated on a stool (seat 0.45 m): head top at about 1.25 m.
  void add_seated_person(float x, float y, Rgb shirt, Rgb trousers, uint16_t inst) {
    const Rgb skin{220, 180, 150};
    add_cylinder(x, y, 0.0f, 0.45f, 0.2f, {60, 60, 60}, 0);                        // stool
    add_box({x - 0.18f, y - 0.45f, 0.45f}, {x + 0.18f, y, 0.6f}, trousers, inst);  // thighs, forward = -y
    for (float k : {-1.0f, 1.0f}) add_cylinder(x + k * 0.1f, y - 0.42f, 0.0f, 0.45f, 0.07f, trousers, inst);
    add_cylinder(x, y, 0.6f, 1.05f, 0.18f, shirt, inst);
    add_sphere({x, y, 1.15f}, 0.11f, skin, inst);
  }
  void clear_shapes() { shapes_.clear(); }

  // Depth noise: sigma = noise_scale * 1.5 mm * z^2 (about a Kinect's), then 1 mm steps.
  Frame render(uint32_t seed = 1, float noise_scale = 1.0f) const {
    Frame f;
    f.depth.resize(k_.width, k_.height);
    f.depth.unit_m = 0.001f;
    f.color.resize(k_.width, k_.height);
    f.truth.instance.assign(size_t(k_.width) * k_.height, 0);
    std::vector<float> best(size_t(k_.width) * k_.height, std::numeric_limits<float>::infinity());
    const Eigen::Matrix3f R = to_ground_.linear();
    const Eigen::Vector3f o = to_ground_.translation();
    auto dir = [&](int u, int v) {
      return Eigen::Vector3f(float((u - k_.cx) / k_.fx), float((v - k_.cy) / k_.fy), 1.0f);
    };
    auto put = [&](int u, int v, float s, Rgb c, uint16_t inst) {
      const size_t i = size_t(v) * k_.width + u;
      if (s > 0 && s < best[i]) {
        best[i] = s;
        uint8_t* px = f.color.at(v, u);
        px[0] = c.r, px[1] = c.g, px[2] = c.b;
        f.truth.instance[i] = inst;
      }
    };
    if (floor)
      for (int v = 0; v < k_.height; ++v)
        for (int u = 0; u < k_.width; ++u) {
          const Eigen::Vector3f d = R * dir(u, v);
          if (d.z() < -1e-6f) {
            const float s = -o.z() / d.z();
            const Eigen::Vector3f p = o + s * d;
            // A checker texture so that colour varies over the floor.
            const bool dark = (int(std::floor(p.x() * 2)) + int(std::floor(p.y() * 2))) & 1;
            Rgb c = floor_color;
            if (dark) c = {uint8_t(c.r * 0.8), uint8_t(c.g * 0.8), uint8_t(c.b * 0.8)};
            put(u, v, s, c, 0);
          }
        }
    for (const Shape& sh : shapes_) {
      int u0 = 0, v0 = 0, u1 = k_.width - 1, v1 = k_.height - 1;
      bounds(sh, u0, v0, u1, v1);
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          const float s = intersect(sh, o, R * dir(u, v));
          if (s > 0) put(u, v, s, sh.color, sh.instance);
        }
    }
    std::mt19937 rng(seed);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    for (size_t i = 0; i < best.size(); ++i) {
      if (!std::isfinite(best[i]) || best[i] > 10.0f) continue;
      const float z = best[i] + noise_scale * 0.0015f * best[i] * best[i] * gauss(rng);
      f.depth.data[i] = uint16_t(std::clamp(std::lround(z * 1000.0f), 0l, 65535l));
    }
    return f;
  }

 private:
  // Pixel bounds of a shape from its ground-frame bounding box (whole image if behind the camera).
  void bounds(const Shape& sh, int& u0, int& v0, int& u1, int& v1) const {
    Eigen::Vector3f lo = sh.lo, hi = sh.hi;
    if (sh.kind == Kind::Cylinder) lo.head<2>().array() -= sh.radius, hi.head<2>().array() += sh.radius;
    if (sh.kind == Kind::Sphere) lo.array() -= sh.radius, hi.array() += sh.radius;
    const Eigen::Isometry3f to_cam = to_ground_.inverse();
    float a0 = 1e9f, b0 = 1e9f, a1 = -1e9f, b1 = -1e9f;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3f p(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(), c & 4 ? hi.z() : lo.z());
      const Eigen::Vector3f q = to_cam * p;
      if (q.z() < 0.05f) return;
      const Eigen::Vector2f px = k_.project(q);
      a0 = std::min(a0, px.x()), a1 = std::max(a1, px.x()), b0 = std::min(b0, px.y()),
      b1 = std::max(b1, px.y());
    }
    u0 = std::max(0, int(a0) - 1), v0 = std::max(0, int(b0) - 1);
    u1 = std::min(k_.width - 1, int(a1) + 1), v1 = std::min(k_.height - 1, int(b1) + 1);
  }
  // Ray o + s d (d not unit: s is the camera depth); returns the nearest s > 0 or -1.
  static float intersect(const Shape& sh, const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
    switch (sh.kind) {
      case Kind::Box: {
        float t0 = -1e9f, t1 = 1e9f;
        for (int a = 0; a < 3; ++a) {
          if (std::abs(d[a]) < 1e-9f) {
            if (o[a] < sh.lo[a] || o[a] > sh.hi[a]) return -1;
            continue;
          }
          float ta = (sh.lo[a] - o[a]) / d[a], tb = (sh.hi[a] - o[a]) / d[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta), t1 = std::min(t1, tb);
        }
        return t0 <= t1 && t0 > 0 ? t0 : -1;
      }
      case Kind::Cylinder: {
        float best = -1;
        const float ox = o.x() - sh.lo.x(), oy = o.y() - sh.lo.y();
        const float a = d.x() * d.x() + d.y() * d.y(), b = 2 * (ox * d.x() + oy * d.y()),
                    c = ox * ox + oy * oy - sh.radius * sh.radius;
        const float disc = b * b - 4 * a * c;
        if (a > 1e-12f && disc >= 0) {
          const float s = (-b - std::sqrt(disc)) / (2 * a);
          const float z = o.z() + s * d.z();
          if (s > 0 && z >= sh.lo.z() && z <= sh.hi.z()) best = s;
        }
        // Caps (the top is what a camera above sees of a stool).
        for (float zc : {sh.lo.z(), sh.hi.z()}) {
          if (std::abs(d.z()) < 1e-9f) continue;
          const float s = (zc - o.z()) / d.z();
          const float px = ox + s * d.x(), py = oy + s * d.y();
          if (s > 0 && px * px + py * py <= sh.radius * sh.radius && (best < 0 || s < best)) best = s;
        }
        return best;
      }
      case Kind::Sphere: {
        const Eigen::Vector3f oc = o - sh.lo;
        const float a = d.squaredNorm(), b = 2 * oc.dot(d), c = oc.squaredNorm() - sh.radius * sh.radius;
        const float disc = b * b - 4 * a * c;
        if (disc < 0) return -1;
        const float s = (-b - std::sqrt(disc)) / (2 * a);
        return s > 0 ? s : -1;
      }
    }
    return -1;
  }

  CameraIntrinsics k_;
  float height_;
  Eigen::Isometry3f to_ground_ = Eigen::Isometry3f::Identity();
  std::vector<Shape> shapes_;
};

}  // namespace actiond::test
