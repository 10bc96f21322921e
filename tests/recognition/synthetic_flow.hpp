#pragma once
// Synthetic flow clouds for the recognition tests: a person-shaped surface (legs, torso, head and
// a right arm) as the camera sees it, with prescribed velocity fields.
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/recognition/random.hpp"

#include <Eigen/Geometry>

#include <cmath>

namespace actiond::test {

enum class Motion { still, wave, walk, rotate_body, expand };

struct PersonPose {
  float yaw = float(M_PI / 2);  // facing direction in the ground frame (pi/2: facing +y)
  Eigen::Vector2f position = Eigen::Vector2f::Zero();
  Motion motion = Motion::still;
  float phase = 0;        // seconds into the motion
  float noise = 0.f;      // velocity noise, m/s
  bool solid = false;     // fill the volume instead of the visible surface
  int points = 1500;
};

// The cloud in the ground frame. The camera looks at the person's front.
inline flow::FlowCloud make_person(const PersonPose& pose, uint64_t seed = 1) {
  recognition::SplitMix64 rng(seed);
  flow::FlowCloud f;
  f.dt = 1.f / 30.f;
  const Eigen::Vector2f fwd(std::cos(pose.yaw), std::sin(pose.yaw)), lat(fwd.y(), -fwd.x());
  // wave: the arm turns about the shoulder at a constant 3 rad/s (a rotating arm).
  const float arm_angle = 3.f * pose.phase, arm_rate = 3.f;
  for (int i = 0; i < pose.points; ++i) {
    // Body part: 0 legs, 1 torso, 2 head, 3 right arm.
    double r = rng.uniform();
    int part = r < 0.35 ? 0 : r < 0.75 ? 1 : r < 0.85 ? 2 : 3;
    float u, s, z;  // lateral, forward, height in the person frame
    Eigen::Vector3f v = Eigen::Vector3f::Zero();  // person frame
    float a = float(pose.solid ? rng.uniform() * 2 * M_PI : (rng.uniform() - 0.5) * M_PI);  // front half
    float rad = pose.solid ? float(std::sqrt(rng.uniform())) : 1.f;
    if (part == 3) {
      // Arm: a segment from the shoulder, rotating in the lateral-up plane.
      float l = float(rng.uniform()) * 0.6f;
      float ang = (pose.motion == Motion::wave ? arm_angle : 0.f) - float(M_PI / 2) + 0.3f;
      u = 0.25f + l * std::cos(ang) + 0.03f * rad * std::sin(a);
      s = 0.03f * rad * std::cos(a);
      z = 1.45f + l * std::sin(ang);
      if (pose.motion == Motion::wave) v = {-l * std::sin(ang) * arm_rate, 0.f, l * std::cos(ang) * arm_rate};
    } else {
      float w = part == 0 ? 0.15f : part == 1 ? 0.2f : 0.1f, d = part == 0 ? 0.1f : part == 1 ? 0.12f : 0.1f;
      float z0 = part == 0 ? 0.f : part == 1 ? 0.85f : 1.5f, z1 = part == 0 ? 0.85f : part == 1 ? 1.5f : 1.75f;
      u = w * rad * std::sin(a);
      s = d * rad * std::cos(a);
      z = z0 + float(rng.uniform()) * (z1 - z0);
      if (part == 0 && pose.motion == Motion::walk) {
        // Legs swing opposite to each other.
        float side = u > 0 ? 1.f : -1.f;
        v.y() = side * 1.2f * std::sin(8.f * pose.phase) * (0.85f - z) / 0.85f;
      }
    }
    if (pose.motion == Motion::walk) v.y() += 1.0f;
    if (pose.motion == Motion::rotate_body) v = {-2.f * s, 2.f * u, 0.f};  // omega = 2 rad/s about up
    if (pose.motion == Motion::expand) v = {0.5f * u, 0.5f * s, 0.5f * (z - 0.9f)};
    v += pose.noise * Eigen::Vector3f(float(rng.normal()), float(rng.normal()), float(rng.normal()));
    Eigen::Vector2f g = pose.position + u * lat + s * fwd;
    Eigen::Vector2f gv = v.x() * lat + v.y() * fwd;
    f.points.push_back(g.x(), g.y(), z, 128, 128, 128);
    f.vx.push_back(gv.x()), f.vy.push_back(gv.y()), f.vz.push_back(v.z());
    f.pvx.push_back(gv.x()), f.pvy.push_back(gv.y()), f.pvz.push_back(v.z());
    f.norm.push_back(v.norm());
    f.defined.push_back(1);
  }
  return f;
}

}  // namespace actiond::test
