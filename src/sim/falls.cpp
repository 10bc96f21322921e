// Falls, lying, lying down on a sofa and rising (the poses behind action_pose for those actions).
//
// A fall is an inverted pendulum: the body, stiff at first, tips about its feet, which stay where
// they were (a trip stops the feet), and reaches the floor after fall_time seconds. A rod of
// length L pivoting about its end obeys theta'' = w^2 sin(theta) with w^2 = 3 g / (2 L); from a
// small initial tilt theta0 (a push, a trip, a faint) its solution is
//   theta(t) = 4 atan(tan(theta0 / 4) e^(w t)),
// so theta0 is chosen to reach the floor (theta = pi / 2) at fall_time: 0.6-1.3 s for the 0.3-0.04 rad
// tilts of a push or a faint, the range measured for real falls (Hsiao & Robinovitch 1998: 0.7 s
// from standing to hip impact, 1.0 s with a stumble). On the way the knees buckle and the arms reach
// out; the joints end in a lying pose of the fall's direction (prone, supine, on a side), and the
// lowest point of the body is on the floor at every instant.
#include "motion_parts.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::sim::detail {

using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

constexpr float kGravity = 9.81f;

Vector2f feet_xy(const BodyState& st) {
  const Vector3f m = 0.25f * (st.joint[FootLeft] + st.joint[FootRight] + st.joint[AnkleLeft] + st.joint[AnkleRight]);
  return m.head<2>();
}

// Where the body is when it starts to tip (tau: seconds into the performance, at most fall_start).
Pose start_pose(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  switch (FallStart(p.fall_from)) {
    case FallStart::Walking: {
      ActionParams g = p;
      g.action = Action::Walking;
      g.t_in = 0;  // at full speed from the first frame: the clip starts mid-walk
      g.curvature = 0;
      g.sustain = true;
      return gait(a, s, g, tau);
    }
    case FallStart::Sitting: {
      ActionParams c = p;
      c.duration = 1.0;
      c.clock = p.clock + tau - 1.0;  // the jitter runs on scene time
      return sit_transition(a, s, c, 1.0, true);
    }
    case FallStart::Standing: break;
  }
  Pose q = rest_pose(s, tau + p.clock);
  ground_contact(a, q);
  return q;
}

// The joints of the lying pose a fall ends in (the root is placed by `between`).
Pose lying_target(const ActionParams& p) {
  Pose q;
  const float down = kPi / 2 - 0.04f;
  switch (FallDirection(p.fall_dir)) {
    case FallDirection::Forwards: {  // prone, the face turned to a side
      q.pelvis_pitch = down;
      q.neck_pitch = -0.45f;
      q.neck_yaw = p.lie_side * 1.0f;
      for (int i = 0; i < 2; ++i) {
        q.leg[i] = Limb{0.05f, 0.08f, 0.05f, 0.15f, 0.6f};
        // The arms end along the body or stretched ahead on the floor, never propping it up
        // (they pass through bracing on the way down).
        const Limb along{0.15f, 0.25f, 0, 0.35f, 0}, ahead{2.9f, 0.35f, 0, 0.3f, 0};
        q.arm[i] = p.arms_up < 0.5f ? along : ahead;
      }
      break;
    }
    case FallDirection::Backwards: {  // supine, one knee a little up
      q.pelvis_pitch = -down;
      q.neck_pitch = 0.25f;
      q.leg[0] = Limb{0.12f, 0.06f, 0.1f, 0.3f, -0.1f};
      q.leg[1] = Limb{0.35f + 0.3f * p.arms_up, 0.06f, 0.1f, 0.8f * p.arms_up + 0.2f, 0.1f};
      for (int i = 0; i < 2; ++i) q.arm[i] = Limb{0.1f, 0.6f + 0.6f * p.arms_up, 0, 0.4f, 0};
      break;
    }
    case FallDirection::Left:
    case FallDirection::Right: {  // on a side, the lower arm in front, the upper leg drawn up
      const bool left = FallDirection(p.fall_dir) == FallDirection::Left;
      q.pelvis_roll = left ? -down : down;  // Rx(-pi/2) turns the body's up axis to +y (its left)
      q.neck_roll = left ? 0.35f : -0.35f;
      const int lower = left ? 0 : 1;
      q.leg[lower] = Limb{0.3f, 0.0f, 0, 0.45f, 0};
      q.leg[1 - lower] = Limb{0.65f, 0.0f, 0, 0.95f, 0};
      q.arm[lower] = Limb{1.35f, 0.1f, 0, 0.5f, 0};
      q.arm[1 - lower] = Limb{0.5f, 0.1f, 0, 0.9f, 0};
      break;
    }
  }
  return q;
}

// The body between a start pose (s = 0) and a lying pose (s = 1): the joints interpolated (the
// arms by arm_w, as they react first), the knees buckling and the hips flexing on the way, the
// whole body turned about the feet, which stay at `pivot`, and its lowest point on the floor.
Pose between(const Actor& a, const Pose& start, const Pose& target, float s, float arm_w, float buckle,
             float hip_bump, const Vector2f& pivot) {
  Pose q = blend(start, target, s);
  const float bump = std::sin(kPi * s);
  for (int i = 0; i < 2; ++i) {
    q.arm[i] = start.arm[i];
    blend_limb(q.arm[i], target.arm[i], arm_w);
    q.leg[i].bend += buckle * bump;
    q.leg[i].flex += hip_bump * bump;
  }
  q.yaw = start.yaw;
  q.root = Vector3f::Zero();
  const BodyState st = forward_kinematics(a, q);
  const Vector2f f = feet_xy(st);
  q.root = Vector3f(pivot.x() - f.x(), pivot.y() - f.y(), -lowest_point(a, st));
  return q;
}

float buckle_of(const ActionParams& p) { return FallDirection(p.fall_dir) == FallDirection::Backwards ? 0.8f : 0.45f; }
float hip_bump_of(const ActionParams& p) { return FallDirection(p.fall_dir) == FallDirection::Backwards ? 0.5f : 0.2f; }

// Small breathing and jitter of a still, lying body (t: scene time).
void breathe(const Style& s, double t, Pose& q) {
  q.chest_pitch += 0.015f * float(std::sin(2 * kPi * 0.25 * t));
  q.spine_pitch += 0.008f * float(std::sin(2 * kPi * 0.25 * t + 0.5));
  q.neck_yaw += 0.4f * s.head_yaw(t);
  q.neck_pitch += 0.4f * s.head_pitch(t);
  q.arm[0].flex += 0.4f * s.arm_l(t);
  q.arm[1].flex += 0.4f * s.arm_r(t);
  q.arm[0].bend += 0.4f * s.elbow_l(t);
  q.arm[1].bend += 0.4f * s.elbow_r(t);
}

// The seated end of lying_down's first part (it sits down on the sofa's front edge).
constexpr float kSitShare = 0.45f;

}  // namespace

Pose fall_pose(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  const double t0 = p.fall_start;
  if (tau <= t0) return start_pose(a, s, p, tau);
  const Pose start = start_pose(a, s, p, t0);
  // The pendulum: a seated body's centre of mass is lower (a shorter rod, a quicker fall).
  const bool seated = FallStart(p.fall_from) == FallStart::Sitting;
  const float L = a.height * (seated ? 0.6f : 1.0f);
  const float w = std::sqrt(3 * kGravity / (2 * L));
  const float end = kPi / 2;
  const float k = std::tan(end / 4) * std::exp(-w * p.fall_time);
  const float theta0 = 4 * std::atan(k);
  const float tf = float(tau - t0);
  const float theta = 4 * std::atan(k * std::exp(w * std::min(tf, p.fall_time)));
  const float u = std::clamp((theta - theta0) / (end - theta0), 0.0f, 1.0f);
  // Momentum of a walk: the body keeps drifting forwards while it tips, slowing to a stop.
  Vector2f drift = Vector2f::Zero();
  if (FallStart(p.fall_from) == FallStart::Walking) {
    const float T = p.fall_time, t = std::min(tf, T);
    drift.x() = p.travel_speed * 0.5f * (t - t * t / (2 * T));
  }
  const Vector2f pivot = feet_xy(forward_kinematics(a, start)) + drift;
  return between(a, start, lying_target(p), u, smoothstep(0.0f, 0.5f, u), buckle_of(p), hip_bump_of(p), pivot);
}

Pose lie_down_pose(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  const float x = std::clamp(float(tau / p.duration), 0.0f, 1.0f);
  ActionParams c = p;
  c.seat_height = p.surface;
  c.duration = kSitShare * p.duration;
  if (x <= kSitShare) return sit_transition(a, s, c, tau, true);
  // Then it lies back on a side along the sofa, the legs swung up onto the seat.
  const Pose seated = sit_transition(a, s, c, c.duration, true);
  const float u = smoothstep(kSitShare, 1.0f, x);
  Pose target;
  const float side = p.lie_side;  // +1: the head goes to +y (its left)
  target.pelvis_roll = -side * (kPi / 2 - 0.08f);
  target.neck_roll = side * 0.5f;
  const int lower = side > 0 ? 0 : 1;
  for (int i = 0; i < 2; ++i) target.leg[i] = Limb{0.45f, 0.04f, 0, 0.75f, 0};
  target.arm[lower] = Limb{1.7f, 0.1f, 0, 1.5f, 0};  // under the head
  target.arm[1 - lower] = Limb{0.5f, 0.1f, 0, 0.6f, 0};
  Pose q = blend(seated, target, u);
  q.yaw = seated.yaw;
  const float lying_z = p.surface - lowest_point(a, forward_kinematics(a, target));  // target.root is 0
  const float z = lerp(seated.root.z(), lying_z, u);
  q.root = Vector3f(seated.root.x(), seated.root.y(), z);
  // Nothing below the floor while the legs swing up.
  const float lo = lowest_point(a, forward_kinematics(a, q));
  if (lo < 0) q.root.z() -= lo;
  return q;
}

Pose lying_pose(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  Pose q;
  if (p.surface > 0) {
    ActionParams c = p;
    c.duration = 1.0;
    q = lie_down_pose(a, s, c, 1.0);
  } else {
    q = fall_pose(a, s, p, p.fall_start + p.fall_time + 0.05);
  }
  breathe(s, tau + p.clock, q);
  // Breathing and jitter move the limbs a little: the body keeps resting on what it lies on.
  q.root.z() += p.surface - lowest_point(a, forward_kinematics(a, q));
  return q;
}

Pose rising_pose(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  const float x = std::clamp(float(tau / p.duration), 0.0f, 1.0f);
  if (p.surface > 0) {
    // Off the sofa: lying down played backwards (sit up, feet to the floor, stand).
    ActionParams c = p;
    c.duration = p.duration;
    return lie_down_pose(a, s, c, (1.0 - x) * p.duration);
  }
  // Off the floor: through kneeling and a crouch to standing, the feet where they lay.
  const Pose lying = fall_pose(a, s, p, p.fall_start + p.fall_time + 0.05);
  const Vector2f pivot = feet_xy(forward_kinematics(a, lying));
  Pose stand = rest_pose(s, tau + p.clock);
  ground_contact(a, stand);
  stand.yaw = lying.yaw;
  const float u = 1.0f - smoothstep(0.05f, 0.95f, x);
  return between(a, stand, lying_target(p), u, u, 1.4f, 0.9f, pivot);
}

}  // namespace actiond::sim::detail
