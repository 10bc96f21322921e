#include "actiond/sim/scene.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {
float smoothstep01(float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}
Vector3f rgb(int r, int g, int b) { return Vector3f(r, g, b) / 255.0f; }
}  // namespace

Eigen::Isometry3f CameraRig::world_from_camera() const {
  // Camera axes (x right, y down, z forward) in the world before yaw and roll.
  Eigen::Matrix3f axes;
  const float c = std::cos(tilt), s = std::sin(tilt);
  axes.col(0) = Vector3f(1, 0, 0);
  axes.col(1) = Vector3f(0, -s, -c);
  axes.col(2) = Vector3f(0, c, -s);
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(yaw, Vector3f::UnitZ()).toRotationMatrix() * axes *
               Eigen::AngleAxisf(roll, Vector3f::UnitZ()).toRotationMatrix();
  T.translation() = Vector3f(0, 0, height);
  return T;
}

Eigen::Vector4f CameraRig::ground_plane_camera() const {
  const Vector3f n = world_from_camera().linear().transpose() * Vector3f::UnitZ();
  return {n.x(), n.y(), n.z(), height};
}

Pose Person::segment_pose(size_t i, double tau) const {
  const ActionSegment& s = timeline[i];
  Pose p = action_pose(actor, style, s.params, tau);
  const float c = std::cos(s.heading), sn = std::sin(s.heading);
  const Vector3f local = p.root;
  p.root = Vector3f(s.origin.x() + c * local.x() - sn * local.y(), s.origin.y() + sn * local.x() + c * local.y(),
                    local.z());
  p.yaw += s.heading;
  return p;
}

Pose Person::pose(double t) const {
  if (timeline.empty()) return Pose{};
  size_t i = 0;
  while (i + 1 < timeline.size() && t >= timeline[i + 1].start) ++i;
  const ActionSegment& s = timeline[i];
  const double tau = std::clamp(t - s.start, 0.0, s.params.duration);
  Pose p = segment_pose(i, tau);
  if (i > 0 && s.blend > 0 && tau < s.blend) {
    const Pose prev = segment_pose(i - 1, timeline[i - 1].params.duration);
    p = blend(prev, p, smoothstep01(float(tau / s.blend)));
  }
  return p;
}

const ActionSegment* Person::segment_at(double t) const {
  if (timeline.empty() || t > end()) return nullptr;
  size_t i = 0;
  while (i + 1 < timeline.size() && t >= timeline[i + 1].start) ++i;
  return &timeline[i];
}

const char* Person::action_at(double t) const {
  const ActionSegment* s = segment_at(t);
  return s ? action_label(s->params.action) : "";
}

void add_chair(std::vector<Box>& out, Vector2f seat, float yaw, float seat_height, const Material& m) {
  // Chair frame: +x is where the sitter looks; the back rest is at -x.
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto place = [&](float lx, float ly, float z, Vector3f half) {
    Box b;
    b.center = Vector3f(seat.x() + c * lx - s * ly, seat.y() + s * lx + c * ly, z);
    b.yaw = yaw;
    b.half = half;
    b.material = m;
    out.push_back(b);
  };
  const float hs = 0.21f, th = 0.025f;
  place(0, 0, seat_height - th, {hs, hs, th});                                   // seat
  place(-hs + 0.015f, 0, seat_height + 0.22f, {0.015f, hs, 0.2f});               // back rest
  for (float lx : {-hs + 0.02f, hs - 0.02f})
    for (float ly : {-hs + 0.02f, hs - 0.02f})
      place(lx, ly, (seat_height - 2 * th) / 2, {0.018f, 0.018f, (seat_height - 2 * th) / 2});
}

void add_table(std::vector<Box>& out, Vector2f center, float yaw, const Material& m) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto place = [&](float lx, float ly, float z, Vector3f half) {
    Box b;
    b.center = Vector3f(center.x() + c * lx - s * ly, center.y() + s * lx + c * ly, z);
    b.yaw = yaw;
    b.half = half;
    b.material = m;
    out.push_back(b);
  };
  place(0, 0, 0.72f, {0.6f, 0.4f, 0.02f});
  for (float lx : {-0.55f, 0.55f})
    for (float ly : {-0.35f, 0.35f}) place(lx, ly, 0.35f, {0.025f, 0.025f, 0.35f});
}

void add_cabinet(std::vector<Box>& out, Vector2f center, float yaw, const Material& m) {
  Box b;
  b.center = Vector3f(center.x(), center.y(), 0.45f);
  b.yaw = yaw;
  b.half = {0.4f, 0.22f, 0.45f};
  b.material = m;
  out.push_back(b);
}

void add_sofa(std::vector<Box>& out, Vector2f seat, float yaw, float seat_height, const Material& m) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto place = [&](float lx, float ly, float z, Vector3f half) {
    Box b;
    b.center = Vector3f(seat.x() + c * lx - s * ly, seat.y() + s * lx + c * ly, z);
    b.yaw = yaw;
    b.half = half;
    b.material = m;
    out.push_back(b);
  };
  const float depth = 0.3f, half_len = 1.1f;
  place(0, 0, seat_height / 2, {depth, half_len, seat_height / 2});              // seat cushion
  place(-depth - 0.09f, 0, 0.42f, {0.09f, half_len + 0.16f, 0.42f});           // back rest
  for (float ly : {-half_len - 0.08f, half_len + 0.08f}) place(0, ly, 0.3f, {depth, 0.08f, 0.3f});  // arm rests
}

void random_room(Scene& scene, Rng& rng, float depth_m, float half_width_m) {
  Room& r = scene.room;
  r.y_min = -0.6f;
  r.y_max = depth_m;
  r.x_min = -half_width_m * float(rng.uniform(0.85, 1.15));
  r.x_max = half_width_m * float(rng.uniform(0.85, 1.15));
  r.height = float(rng.uniform(2.6, 3.1));
  const Vector3f floors[] = {rgb(150, 120, 90), rgb(120, 120, 125), rgb(190, 180, 160), rgb(90, 70, 55)};
  r.floor.base = floors[rng.uniform_int(0, 3)];
  r.floor.second = r.floor.base * 0.7f;
  r.floor.pattern = rng.chance(0.5) ? Pattern::Tiles : Pattern::Wood;
  r.floor.scale = r.floor.pattern == Pattern::Tiles ? float(rng.uniform(0.3, 0.6)) : float(rng.uniform(0.12, 0.2));
  const Vector3f walls[] = {rgb(225, 222, 210), rgb(200, 210, 215), rgb(230, 215, 190), rgb(180, 185, 180)};
  r.wall.base = walls[rng.uniform_int(0, 3)];
  r.wall.second = r.wall.base * 0.92f;
  r.wall.pattern = Pattern::Speckle;
  r.wall.scale = 0.02f;
  r.ceiling.base = rgb(235, 235, 235);
  r.ceiling.pattern = Pattern::Plain;
  scene.light_dir = Vector3f(float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.8, 0.0)), 1.0f).normalized();
  scene.ambient = float(rng.uniform(0.35, 0.55));
}

CameraRig random_rig(Rng& rng, const CameraIntrinsics& k, float height, float tilt) {
  CameraRig rig;
  rig.intrinsics = k;
  // Mounting jitter (thesis 6.2.1: "minor variations in the camera position and orientation").
  rig.height = height + float(rng.uniform(-0.03, 0.03));
  rig.tilt = tilt + float(rng.uniform(-0.025, 0.025));
  rig.roll = float(rng.uniform(-0.02, 0.02));
  rig.yaw = float(rng.uniform(-0.035, 0.035));
  return rig;
}

}  // namespace actiond::sim
