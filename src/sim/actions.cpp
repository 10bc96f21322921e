#include "actiond/sim/actions.hpp"

#include "actiond/core/error.hpp"
#include "motion_parts.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>

namespace actiond::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

const char* kLabels[kActionCount] = {
    "standing",   "hand_waving", "sitting_down", "getting_up",   "pointing",    "walking",
    "jogging",    "running",     "crouching",    "standing_up",  "check_watch", "cross_arms",
    "scratch_head", "kick",      "punch",        "turn_around",  "pick_up",     "throw_bottom_up",
    "throw_over_head", "falling",  "lying",      "lying_down",   "rising"};

}  // namespace

namespace detail {

float smoothstep(float e0, float e1, float x) {
  if (e1 <= e0) return x >= e1 ? 1.0f : 0.0f;
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}
// Up over [a0, a1], down over [b0, b1].
float envelope(float x, float a0, float a1, float b0, float b1) {
  return smoothstep(a0, a1, x) * (1.0f - smoothstep(b0, b1, x));
}
float lerp(float a, float b, float w) { return a + w * (b - a); }

// A keyframed curve through (x, value) keys: cubic Hermite with Catmull-Rom tangents (zero at
// the ends), so that motions flow through the keys instead of stopping at each.
float track(float x, std::initializer_list<Key> keys) {
  const Key* k = keys.begin();
  const int n = int(keys.size());
  if (x <= k[0].x) return k[0].v;
  if (x >= k[n - 1].x) return k[n - 1].v;
  int i = 0;
  while (i + 1 < n - 1 && x > k[i + 1].x) ++i;
  auto tangent = [&](int j) {
    if (j == 0 || j == n - 1) return 0.0f;
    return (k[j + 1].v - k[j - 1].v) / (k[j + 1].x - k[j - 1].x);
  };
  const float h = k[i + 1].x - k[i].x, t = (x - k[i].x) / h;
  const float t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * k[i].v + (t3 - 2 * t2 + t) * h * tangent(i) + (-2 * t3 + 3 * t2) * k[i + 1].v +
         (t3 - t2) * h * tangent(i + 1);
}

void blend_limb(Limb& l, const Limb& target, float w) {
  l.flex = lerp(l.flex, target.flex, w), l.abd = lerp(l.abd, target.abd, w);
  l.twist = lerp(l.twist, target.twist, w), l.bend = lerp(l.bend, target.bend, w), l.end = lerp(l.end, target.end, w);
}

// Standing still, with weight shift, breathing and small head and arm motions.
Pose rest_pose(const Style& s, double t) {
  Pose p;
  p.chest_pitch = s.slouch + s.chest_pitch(t) + 0.01f * float(std::sin(2 * kPi * 0.25 * t));  // breathing
  p.chest_roll = s.chest_roll(t);
  p.neck_yaw = s.head_yaw(t);
  p.neck_pitch = s.head_pitch(t) - 0.6f * s.slouch;
  const float w = s.sway(t);
  p.pelvis_roll = w;
  p.spine_roll = -0.6f * w;
  for (int i = 0; i < 2; ++i) {
    const float side = i == 0 ? 1.0f : -1.0f;
    p.arm[i].abd = s.arm_rest_abd;
    p.arm[i].flex = (i == 0 ? s.arm_l : s.arm_r)(t);
    p.arm[i].bend = s.elbow_rest + (i == 0 ? s.elbow_l : s.elbow_r)(t);
    p.leg[i].abd = -side * w + 0.03f;
  }
  return p;
}

// Puts the lowest sole on the floor.
void ground_contact(const Actor& a, Pose& p, float lift) {
  p.root.z() = 0;
  const float lo = sole_height(a, forward_kinematics(a, p));
  p.root.z() = -lo + lift;
}

// Legs by inverse kinematics with the feet planted at (foot_x, +-stance) and flat on the floor.
void planted_legs(const Actor& a, Pose& p, float foot_x) {
  for (int i = 0; i < 2; ++i) {
    const Vector2f ang = leg_ik(a, Vector2f(p.root.x(), p.root.z()), Vector2f(foot_x, a.ankle_height()));
    const float phi_t = ang.x(), phi_s = ang.y();
    p.leg[i].flex = phi_t + p.pelvis_pitch;
    p.leg[i].bend = phi_t - phi_s;
    p.leg[i].end = -phi_s;
    p.leg[i].abd = 0.04f;
    p.leg[i].twist = 0.08f;
  }
}

// Foot flat on the floor for a leg whose thigh and knee angles are given.
float flat_ankle(const Pose& p, const Limb& leg) { return leg.bend - leg.flex + p.pelvis_pitch; }

// Arc length travelled by time tau with speed ramps of ramp seconds at both ends.
double travelled(double tau, double D, double v, double ramp) {
  if (ramp <= 0) return v * tau;
  const double R = std::min(ramp, D / 2);
  auto up = [R](double t) {
    const double u = std::clamp(t / R, 0.0, 1.0);
    return R * (u * u * u - u * u * u * u / 2);
  };
  double s;
  if (tau <= R) s = up(tau);
  else if (tau <= D - R) s = R / 2 + (tau - R);
  else {
    const double w = std::clamp((tau - (D - R)) / R, 0.0, 1.0);
    s = R / 2 + (D - 2 * R) + R * (w - (w * w * w - w * w * w * w / 2));
  }
  return v * s;
}
float speed_envelope(double tau, double D, double ramp) {
  if (ramp <= 0) return 1.0f;
  const double R = std::min(ramp, D / 2);
  return smoothstep(0, float(R), float(tau)) * (1.0f - smoothstep(float(D - R), float(D), float(tau)));
}

Pose gait(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  Pose q = rest_pose(s, tau + p.clock);
  // sustain: a walk that ends in a trip keeps its speed to the end.
  const double D = p.sustain ? 1e9 : p.duration, v = p.travel_speed;
  const double ramp = p.t_in;  // locomotion: t_in holds the speed ramp in seconds
  const float e = speed_envelope(tau, D, ramp);
  const double dist = travelled(tau, D, v, ramp);
  const int kind = p.action == Action::Walking ? 0 : p.action == Action::Jogging ? 1 : 2;
  const float f = p.freq;  // stride frequency (Hz)
  const float stride = float(v) / f;
  const float leg_len = a.thigh() + a.shank();
  const float reach = kind == 0 ? 1.0f : kind == 1 ? 0.72f : 0.6f;
  const float A = e * std::asin(std::min(0.8f, reach * stride / 4.0f / leg_len)) * s.amplitude;
  const float phi = p.phase0 + 2 * kPi * float(dist / stride);
  const float knee_swing = kind == 0 ? deg(58) : kind == 1 ? deg(85) : deg(105);
  const float knee_stance = kind == 0 ? deg(5) : kind == 1 ? deg(14) : deg(20);
  const float bias = kind == 0 ? deg(4) : kind == 1 ? deg(10) : deg(16);
  const float lean = kind == 0 ? deg(2) : kind == 1 ? deg(6) : deg(11);
  q.pelvis_pitch = e * lean * 0.5f;
  q.spine_pitch = e * lean * 0.5f;
  q.chest_yaw = -e * deg(5) * std::sin(phi);
  q.pelvis_roll = e * deg(2.5f) * std::cos(2 * phi);
  for (int i = 0; i < 2; ++i) {
    const float ph = phi + (i == 0 ? 0.0f : kPi);
    Limb& L = q.leg[i];
    L.flex = A * std::sin(ph) + e * bias;
    L.abd = 0.02f;
    const float sw = std::max(0.0f, std::cos(ph + 0.6f));
    L.bend = e * (knee_stance + knee_swing * sw * sw) + (1 - e) * 0.02f;
    L.end = flat_ankle(q, L) + e * deg(10) * std::max(0.0f, std::cos(ph));
    Limb& R = q.arm[i];
    R.flex = -A * 0.9f * s.arm_swing * std::sin(ph) + e * (kind == 0 ? 0.0f : deg(10));
    R.bend = lerp(s.elbow_rest, kind == 0 ? deg(18) : kind == 1 ? deg(80) : deg(95), e) +
             e * deg(8) * std::sin(ph);
    R.abd = s.arm_rest_abd + e * deg(3);
  }
  const float k = p.curvature;
  const float sd = float(dist);
  if (std::abs(k) < 1e-5f) q.root.x() = sd, q.root.y() = 0;
  else q.root.x() = std::sin(k * sd) / k, q.root.y() = (1 - std::cos(k * sd)) / k;
  q.yaw = k * sd;
  const float flight = e * (kind == 0 ? 0.0f : kind == 1 ? 0.03f : 0.06f) * std::max(0.0f, std::sin(2 * phi));
  ground_contact(a, q, flight);
  return q;
}

// Hip trajectory of sitting down (progress 0 = standing, 1 = seated) and the seated hip point.
Vector2f seated_hip(const Actor& a, const ActionParams& p) {
  return {-0.92f * a.thigh(), p.seat_height + 0.057f * a.height};
}

Pose sit_transition(const Actor& a, const Style& s, const ActionParams& p, double tau, bool down) {
  const float x = std::clamp(float(tau / p.duration), 0.0f, 1.0f);
  Pose q = rest_pose(s, tau + p.clock);
  const Vector2f seat = seated_hip(a, p);
  const float z0 = a.hip_height();
  float hx, hz, lean;
  if (down) {
    hx = seat.x() * smoothstep(0.12f, 0.85f, x);
    hz = lerp(z0, seat.y(), smoothstep(0.1f, 0.9f, x));
    lean = p.lean * std::sin(kPi * smoothstep(0.03f, 0.92f, x)) + deg(6) * smoothstep(0.7f, 1.0f, x);
  } else {
    hx = seat.x() * (1.0f - smoothstep(0.1f, 0.6f, x));
    hz = lerp(seat.y(), z0, smoothstep(0.25f, 0.92f, x));
    lean = p.lean * std::sin(kPi * smoothstep(0.0f, 0.88f, x)) + deg(6) * (1.0f - smoothstep(0.0f, 0.25f, x));
  }
  const float seated = down ? smoothstep(0.6f, 1.0f, x) : 1.0f - smoothstep(0.0f, 0.4f, x);
  q.root = {hx, 0, hz};
  q.pelvis_pitch = 0.45f * lean;
  q.spine_pitch = 0.35f * lean;
  q.chest_pitch += 0.2f * lean;
  planted_legs(a, q, 0.0f);
  const float reach = down ? std::sin(kPi * smoothstep(0.1f, 0.8f, x)) : std::sin(kPi * smoothstep(0.05f, 0.7f, x));
  for (int i = 0; i < 2; ++i) {
    q.arm[i].flex += deg(25) * reach * s.amplitude + deg(25) * seated;
    q.arm[i].bend += deg(45) * seated;
  }
  q.neck_pitch += -0.4f * lean;
  return q;
}

}  // namespace detail

namespace {

using namespace detail;

Pose crouch_transition(const Actor& a, const Style& s, const ActionParams& p, double tau, float w) {
  Pose q = rest_pose(s, tau + p.clock);
  const float z0 = a.hip_height();
  q.root = {-0.22f * (1.0f - p.depth) * w * a.height / 1.75f, 0, lerp(z0, z0 * p.depth, w)};
  q.pelvis_pitch = 0.55f * p.lean * w;
  q.spine_pitch = 0.3f * p.lean * w;
  q.chest_pitch += 0.15f * p.lean * w;
  q.neck_pitch -= 0.5f * p.lean * w;
  planted_legs(a, q, 0.02f);
  for (int i = 0; i < 2; ++i) {
    q.arm[i].flex += deg(35) * w * s.amplitude + p.lean * w * 0.4f;
    q.arm[i].bend += deg(25) * w;
  }
  return q;
}

int dominant(const Style& s) { return s.right_handed ? 1 : 0; }
float side_of(int i) { return i == 0 ? 1.0f : -1.0f; }

}  // namespace

const char* action_label(Action a) { return int(a) < kActionCount ? kLabels[int(a)] : "?"; }

std::optional<Action> parse_action(const std::string& label) {
  for (int i = 0; i < kActionCount; ++i)
    if (label == kLabels[i]) return Action(i);
  return std::nullopt;
}

std::vector<Action> action_set(const std::string& name) {
  using A = Action;
  if (name == "thesis6") return {A::Standing, A::HandWaving, A::SittingDown, A::GettingUp, A::Pointing, A::Walking};
  if (name == "globalcues")
    return {A::Standing, A::Walking, A::Jogging, A::Running, A::Crouching, A::StandingUp, A::SittingDown};
  if (name == "ias15")
    return {A::Standing,   A::HandWaving, A::SittingDown, A::GettingUp, A::Pointing,   A::Walking,
            A::CheckWatch, A::CrossArms,  A::ScratchHead, A::Kick,      A::Punch,      A::TurnAround,
            A::PickUp,     A::ThrowBottomUp, A::ThrowOverHead};
  if (name == "falls") return {A::Falling, A::Lying, A::LyingDown, A::Rising};
  if (name == "fallfree")
    return {A::Standing, A::Walking,   A::SittingDown, A::GettingUp, A::Crouching, A::StandingUp,
            A::PickUp,   A::LyingDown, A::Lying,       A::Rising};
  if (name == "all") {
    std::vector<Action> all;
    for (int i = 0; i < kActionCount; ++i) all.push_back(Action(i));
    return all;
  }
  std::vector<Action> out;
  size_t pos = 0;
  while (pos <= name.size()) {
    const size_t comma = std::min(name.find(',', pos), name.size());
    const std::string label = name.substr(pos, comma - pos);
    pos = comma + 1;
    auto a = parse_action(label);
    if (a) {
      out.push_back(*a);
      continue;
    }
    // A set within the list ("thesis6,lying_down"): its actions, each once.
    if (label.empty() || (comma == name.size() && out.empty()))
      throw InputError("actions: '" + label +
                       "' is not an action set (thesis6, globalcues, ias15, falls, fallfree, all) or an action label");
    for (Action b : action_set(label))
      if (std::find(out.begin(), out.end(), b) == out.end()) out.push_back(b);
  }
  return out;
}

Posture posture_before(Action a) {
  if (a == Action::Lying || a == Action::Rising) return Posture::Lying;
  return a == Action::GettingUp ? Posture::Seated : a == Action::StandingUp ? Posture::Crouched : Posture::Standing;
}
Posture posture_after(Action a) {
  if (a == Action::Falling || a == Action::Lying || a == Action::LyingDown) return Posture::Lying;
  return a == Action::SittingDown ? Posture::Seated : a == Action::Crouching ? Posture::Crouched : Posture::Standing;
}

const char* fall_direction_name(uint8_t d) {
  static const char* names[] = {"forwards", "backwards", "left", "right"};
  return d < 4 ? names[d] : "?";
}
const char* fall_start_name(uint8_t f) {
  static const char* names[] = {"standing", "walking", "sitting"};
  return f < 3 ? names[f] : "?";
}
bool is_locomotion(Action a) { return a == Action::Walking || a == Action::Jogging || a == Action::Running; }

Style random_style(Rng& rng, const Actor& actor) {
  Style s;
  s.speed = float(rng.uniform(0.7, 1.4));
  s.amplitude = float(rng.uniform(0.8, 1.2));
  s.slouch = float(rng.uniform(-0.03, 0.12));
  s.arm_rest_abd = float(rng.uniform(0.08, 0.2)) + 0.08f * (actor.girth - 1.0f);
  s.elbow_rest = float(rng.uniform(0.08, 0.3));
  s.arm_swing = float(rng.uniform(0.6, 1.3));
  s.cadence = float(rng.uniform(0.92, 1.08));
  s.right_handed = actor.right_handed;
  s.head_yaw = SmoothNoise(rng, deg(float(rng.uniform(3, 8))), 0.05f, 0.4f);
  s.head_pitch = SmoothNoise(rng, deg(3), 0.05f, 0.4f);
  s.chest_roll = SmoothNoise(rng, deg(1.5f), 0.05f, 0.3f);
  s.chest_pitch = SmoothNoise(rng, deg(1.5f), 0.05f, 0.3f);
  s.arm_l = SmoothNoise(rng, deg(3), 0.1f, 0.5f);
  s.arm_r = SmoothNoise(rng, deg(3), 0.1f, 0.5f);
  s.elbow_l = SmoothNoise(rng, deg(3), 0.1f, 0.5f);
  s.elbow_r = SmoothNoise(rng, deg(3), 0.1f, 0.5f);
  s.sway = SmoothNoise(rng, deg(float(rng.uniform(0.8, 2.0))), 0.05f, 0.3f);
  return s;
}

ActionParams random_action_params(Action a, Rng& rng, const Style& style, const Actor& actor, double duration_s) {
  ActionParams p;
  p.action = a;
  p.seed = rng.next();
  struct Range {
    float lo, hi;
  };
  static const Range kDur[kActionCount] = {{2, 5},     {2.5, 4.5}, {1.8, 3},   {1.6, 2.8}, {2, 4},
                                           {2, 5},     {1.5, 3},   {1, 2.5},   {1.8, 3},   {1.5, 2.5},
                                           {2.2, 4},   {2.5, 4.5}, {2, 4},     {1.2, 2},   {1.2, 2.5},
                                           {1.5, 3},   {2.2, 4},   {1.4, 2.4}, {1.5, 2.5},
                                           {1.2, 2},   {3, 6},     {3, 5},     {2.5, 4}};
  const Range r = kDur[int(a)];
  const bool gesture_speed = !is_locomotion(a) && a != Action::Standing;
  double D = rng.uniform(r.lo, r.hi) / (gesture_speed ? style.speed : 1.0f);
  if (a == Action::Punch) {
    p.reps = rng.uniform_int(1, 3);
    D = std::max(D, (0.7 + 0.45 * p.reps) / style.speed);
  }
  p.duration = duration_s > 0 ? duration_s : std::clamp(D, 1.0, 7.0);
  const float in = float(rng.uniform(0.45, 0.9)) / style.speed, out = float(rng.uniform(0.45, 0.9)) / style.speed;
  p.t_in = std::clamp(in / float(p.duration), 0.08f, 0.4f);
  p.t_out = 1.0f - std::clamp(out / float(p.duration), 0.08f, 0.4f);
  p.phase0 = float(rng.uniform(0, 2 * kPi));
  p.seat_height = float(rng.uniform(0.42, 0.48));
  switch (a) {
    case Action::Walking:
      p.travel_speed = float(rng.uniform(3.0, 5.5) / 3.6);
      p.freq = (0.55f + 0.3f * p.travel_speed) * style.cadence;
      break;
    case Action::Jogging:
      p.travel_speed = float(rng.uniform(6.0, 8.0) / 3.6);
      p.freq = (1.22f + 0.05f * p.travel_speed) * style.cadence;
      break;
    case Action::Running:
      p.travel_speed = float(rng.uniform(9.0, 14.0) / 3.6);
      p.freq = (1.3f + 0.06f * p.travel_speed) * style.cadence;
      break;
    case Action::HandWaving: p.freq = float(rng.uniform(1.5, 2.6)) * std::sqrt(style.speed); break;
    case Action::ScratchHead: p.freq = float(rng.uniform(2.5, 4.0)); break;
    case Action::TurnAround: p.turn = (rng.chance(0.5) ? 1.0f : -1.0f) * float(kPi + rng.uniform(-0.35, 0.35)); break;
    case Action::Pointing:
      p.aim_yaw = float(rng.uniform(-0.6, 0.2));
      p.aim_pitch = float(rng.uniform(-0.25, 0.2));
      break;
    case Action::Crouching:
    case Action::StandingUp:
      p.depth = float(rng.uniform(0.42, 0.72));
      p.lean = float(rng.uniform(0.3, 0.7)) + 0.6f * (p.depth - 0.42f);
      break;
    case Action::PickUp:
      p.depth = float(rng.uniform(0.55, 0.85));
      p.lean = float(rng.uniform(0.6, 1.05));
      break;
    case Action::SittingDown:
    case Action::GettingUp: p.lean = float(rng.uniform(0.3, 0.6)); break;
    case Action::Falling:
    case Action::Lying:
    case Action::LyingDown:
    case Action::Rising: {
      // One draw for every fall-related performance, so that a clip of lying or rising has a
      // fall (or a sofa) behind it.
      p.fall_dir = uint8_t(rng.uniform_int(0, 3));
      p.fall_from = uint8_t(rng.uniform_int(0, 2));
      // Backwards off a chair would tip the chair: from sitting people fall forwards or sideways.
      if (p.fall_from == uint8_t(FallStart::Sitting) && p.fall_dir == uint8_t(FallDirection::Backwards))
        p.fall_dir = uint8_t(FallDirection::Forwards);
      p.fall_start = float(rng.uniform(0.2, 0.5));
      p.fall_time = float(rng.uniform(0.6, 1.3));
      p.arms_up = float(rng.uniform(0, 1));
      p.lie_side = rng.chance(0.5) ? 1.0f : -1.0f;
      p.seat_height = float(rng.uniform(0.42, 0.48));
      p.travel_speed = float(rng.uniform(3.0, 5.0) / 3.6);  // from walking
      p.freq = (0.55f + 0.3f * p.travel_speed) * style.cadence;
      p.lean = float(rng.uniform(0.3, 0.6));
      // Lying and rising clips: on the floor after a fall, or on a sofa (lying_down is always on one).
      p.surface = a == Action::LyingDown || ((a == Action::Lying || a == Action::Rising) && rng.chance(0.5))
                      ? float(rng.uniform(0.40, 0.48))
                      : 0.0f;
      if (p.surface > 0) p.seat_height = p.surface;
      if (a == Action::Falling)
        D = p.fall_start + p.fall_time + rng.uniform(0.3, 0.6);  // the start posture, the fall, the impact
      p.duration = duration_s > 0 ? duration_s : std::clamp(D, 1.0, 7.0);
      break;
    }
    default: break;
  }
  if (is_locomotion(a)) p.curvature = float(rng.uniform(-0.08, 0.08)), p.t_in = 0, p.t_out = 1;
  (void)actor;
  return p;
}

Vector2f chair_position(const Actor& actor, const ActionParams& p) {
  return {seated_hip(actor, p).x() - 0.04f, 0.0f};
}

Vector2f sofa_position(const Actor& actor, const ActionParams& p) {
  // The sitter's hip over the middle of a 0.6 m deep seat, a little behind the chair's spot.
  return {seated_hip(actor, p).x() - 0.06f, 0.0f};
}

float gait_phase_at_end(const ActionParams& p) {
  // gait(): phase = phase0 + 2 pi dist / stride with stride = v / f and the speed ramps.
  const double D = p.sustain ? 1e9 : p.duration;
  const double dist = travelled(p.duration, D, p.travel_speed, p.t_in);
  return float(std::remainder(p.phase0 + 2 * kPi * dist * p.freq / std::max(1e-3f, p.travel_speed), 2 * kPi));
}

namespace {

// A moment of an action, what its pose is made from.
struct Moment {
  const Style& s;
  const ActionParams& p;
  double tau;  // seconds into the action
  float x;     // tau / duration, in [0, 1]
  float amp;   // the style's amplitude
  int d;       // the dominant side
  float ds;    // side_of(d)
};

// Gestures made on the feet: each changes the rest pose of the moment (standing() puts the
// result on the floor).
void look_around(Pose& q, const Moment& m) {  // now and then
  q.neck_yaw += 0.35f * m.amp * envelope(m.x, 0.3f, 0.45f, 0.6f, 0.8f) * (m.p.phase0 > kPi ? 1.0f : -1.0f);
}

void wave_hand(Pose& q, const Moment& m) {
  const ActionParams& p = m.p;
  const float e = envelope(m.x, 0.02f, p.t_in, p.t_out, 0.98f);
  const float w = std::sin(2 * kPi * p.freq * float(m.tau));
  const Limb target{deg(18), deg(80) * m.amp, deg(90), deg(95) + deg(28) * m.amp * w, deg(12) * w};
  blend_limb(q.arm[1], target, e);
  q.chest_roll -= deg(3) * e;
}

void point(Pose& q, const Moment& m) {
  const ActionParams& p = m.p;
  const float e = envelope(m.x, 0.02f, p.t_in, p.t_out, 0.98f);
  const Limb target{deg(85) + p.aim_pitch, deg(12) - 0.7f * p.aim_yaw, deg(10), deg(8), deg(-5)};
  blend_limb(q.arm[1], target, e);
  q.chest_yaw += 0.3f * p.aim_yaw * e;
  q.neck_yaw += 0.5f * p.aim_yaw * e;
  q.neck_pitch -= 0.5f * p.aim_pitch * e;
}

void check_watch(Pose& q, const Moment& m) {
  const int w = 1 - m.d;  // the watch is on the non-dominant wrist
  const float e = envelope(m.x, 0.02f, m.p.t_in, m.p.t_out, 0.98f);
  blend_limb(q.arm[w], Limb{deg(45), deg(-8), deg(-70), deg(112), deg(15)}, e);
  q.neck_pitch += deg(28) * e;
  q.neck_yaw += side_of(w) * deg(15) * e;
}

void cross_arms(Pose& q, const Moment& m) {
  const float e = envelope(m.x, 0.02f, m.p.t_in, m.p.t_out, 0.98f);
  blend_limb(q.arm[0], Limb{deg(28), deg(12), deg(-75), deg(108), 0}, e);
  blend_limb(q.arm[1], Limb{deg(36), deg(12), deg(-78), deg(102), 0}, e);
}

void scratch_head(Pose& q, const Moment& m) {
  const ActionParams& p = m.p;
  const float e = envelope(m.x, 0.02f, p.t_in, p.t_out, 0.98f);
  const float w = std::sin(2 * kPi * p.freq * float(m.tau));
  blend_limb(q.arm[m.d], Limb{deg(130), deg(20), deg(-40), deg(125) + deg(7) * w, deg(20) * w}, e);
  q.neck_roll += -m.ds * deg(8) * e;
  q.neck_pitch += deg(8) * e;
}

void kick(Pose& q, const Moment& m) {
  const float x = m.x;
  Limb& k = q.leg[m.d];
  k.flex = m.amp * track(x, {{0, 0}, {0.25f, -0.35f}, {0.45f, 1.25f}, {0.58f, 0.95f}, {0.85f, 0}, {1, 0}});
  k.bend = track(x, {{0, 0.04f}, {0.25f, 1.3f}, {0.42f, 0.3f}, {0.5f, 0.08f}, {0.66f, 0.7f}, {0.86f, 0.08f}, {1, 0.04f}});
  k.end = flat_ankle(q, k) * (1 - envelope(x, 0.2f, 0.35f, 0.6f, 0.85f)) - 0.35f * envelope(x, 0.2f, 0.35f, 0.6f, 0.85f);
  Limb& st = q.leg[1 - m.d];
  st.bend = 0.18f * envelope(x, 0.1f, 0.3f, 0.7f, 0.9f);
  st.flex = 0.09f * envelope(x, 0.1f, 0.3f, 0.7f, 0.9f);
  st.end = flat_ankle(q, st);
  q.pelvis_pitch = -0.15f * envelope(x, 0.2f, 0.45f, 0.55f, 0.85f);
  for (int i = 0; i < 2; ++i) q.arm[i].abd += 0.35f * envelope(x, 0.15f, 0.4f, 0.6f, 0.9f);
}

void punch(Pose& q, const Moment& m) {
  const ActionParams& p = m.p;
  const float x = m.x;
  const float g = envelope(x, 0.0f, 0.18f, 0.85f, 1.0f);
  const Limb guard{deg(45), deg(18), deg(-35), deg(115), 0};
  blend_limb(q.arm[0], guard, g);
  blend_limb(q.arm[1], guard, g);
  float ext = 0;
  const float span = 0.62f;  // punches fall in [0.2, 0.82] of the duration
  for (int r = 0; r < p.reps; ++r) {
    const float c = 0.2f + span * (r + 0.5f) / float(p.reps);
    const float hw = std::min(0.45f * span / float(p.reps), 0.25f / float(p.duration) + 0.02f);
    ext = std::max(ext, track(x, {{c - hw, 0}, {c - 0.2f * hw, 1}, {c + 0.1f * hw, 1}, {c + hw, 0}}));
  }
  const Limb reach{deg(88), deg(6), deg(-10), deg(8), 0};
  blend_limb(q.arm[m.d], reach, ext * m.amp > 1 ? 1.0f : ext);
  q.chest_yaw += -m.ds * deg(18) * ext;
  q.spine_yaw += -m.ds * deg(8) * ext;
  q.leg[0].bend = q.leg[1].bend = 0.12f * g;
  q.leg[0].flex = q.leg[1].flex = 0.06f * g;
  for (int i = 0; i < 2; ++i) q.leg[i].end = flat_ankle(q, q.leg[i]);
}

void turn_around(Pose& q, const Moment& m) {
  const ActionParams& p = m.p;
  const float x = m.x;
  const float u = smoothstep(0.08f, 0.92f, x);
  q.yaw = p.turn * u;
  const float steps = 2.0f + std::floor(std::abs(p.turn) * 1.0f);
  const float ph = kPi * steps * smoothstep(0.05f, 0.95f, x);
  for (int i = 0; i < 2; ++i) {
    const float lift = std::max(0.0f, std::sin(ph + (i == 0 ? 0.0f : kPi / 2)));
    q.leg[i].flex = deg(22) * lift * m.amp;
    q.leg[i].bend = deg(40) * lift * m.amp;
    q.leg[i].end = flat_ankle(q, q.leg[i]);
  }
  q.neck_yaw += 0.25f * (p.turn > 0 ? 1.0f : -1.0f) * envelope(x, 0.0f, 0.2f, 0.7f, 0.95f);
}

void throw_bottom_up(Pose& q, const Moment& m) {
  const Style& s = m.s;
  const float x = m.x;
  Limb& arm = q.arm[m.d];
  arm.flex = m.amp * track(x, {{0, 0}, {0.32f, -0.75f}, {0.52f, 1.7f}, {0.6f, 1.95f}, {0.9f, 0.05f}, {1, 0}});
  arm.bend = track(x, {{0, s.elbow_rest}, {0.3f, 0.25f}, {0.5f, 0.12f}, {0.9f, s.elbow_rest}});
  arm.end = track(x, {{0, 0}, {0.32f, -0.4f}, {0.55f, 0.5f}, {0.9f, 0}});
  const float dip = track(x, {{0, 0}, {0.32f, 1}, {0.55f, 0.2f}, {0.9f, 0}});
  q.pelvis_pitch = 0.15f * dip;
  q.spine_pitch = 0.15f * dip;
  for (int i = 0; i < 2; ++i) {
    q.leg[i].bend = 0.35f * dip;
    q.leg[i].flex = 0.17f * dip + q.pelvis_pitch;
    q.leg[i].end = flat_ankle(q, q.leg[i]);
  }
  q.chest_yaw += m.ds * 0.2f * track(x, {{0, 0}, {0.32f, 1}, {0.55f, -0.6f}, {0.9f, 0}});
}

void throw_over_head(Pose& q, const Moment& m) {
  const Style& s = m.s;
  const float x = m.x;
  const int d = m.d;
  Limb& arm = q.arm[d];
  arm.flex = m.amp * track(x, {{0, 0}, {0.35f, 2.7f}, {0.52f, 2.65f}, {0.68f, 1.3f}, {0.8f, 0.7f}, {1, 0}});
  arm.bend = track(x, {{0, s.elbow_rest}, {0.35f, 1.9f}, {0.52f, 2.0f}, {0.66f, 0.35f}, {0.8f, 0.2f}, {1, s.elbow_rest}});
  arm.abd = track(x, {{0, s.arm_rest_abd}, {0.35f, 0.4f}, {0.68f, 0.2f}, {1, s.arm_rest_abd}});
  arm.twist = track(x, {{0, 0}, {0.35f, 0.5f}, {0.68f, 0}, {1, 0}});
  const float lean = track(x, {{0, 0}, {0.45f, -0.18f}, {0.72f, 0.3f}, {1, 0}});
  q.pelvis_pitch = 0.4f * lean;
  q.spine_pitch = 0.6f * lean;
  q.chest_yaw += m.ds * track(x, {{0, 0}, {0.45f, 0.35f}, {0.72f, -0.3f}, {1, 0}});
  q.arm[1 - d].flex = 0.6f * track(x, {{0, 0}, {0.45f, 0.8f}, {0.75f, 0.2f}, {1, 0}});
  for (int i = 0; i < 2; ++i) q.leg[i].end = flat_ankle(q, q.leg[i]);
}

// The rest pose of the moment with `gesture` made, on the floor.
Pose standing(const Actor& a, const Moment& m, void (*gesture)(Pose&, const Moment&)) {
  Pose q = rest_pose(m.s, m.tau + m.p.clock);
  gesture(q, m);
  ground_contact(a, q);
  return q;
}

Pose pick_up(const Actor& a, const Moment& m) {
  const ActionParams& p = m.p;
  const float w = envelope(m.x, 0.05f, 0.4f, 0.6f, 0.95f);
  Pose q = crouch_transition(a, m.s, p, m.tau, w);
  Limb& arm = q.arm[m.d];
  arm.flex = (0.55f * p.lean + 0.3f * p.lean + 0.15f * p.lean) * w + deg(20) * w;
  arm.bend = deg(10);
  q.arm[1 - m.d].flex = deg(30) * w;
  q.arm[1 - m.d].bend = deg(50) * w + m.s.elbow_rest;
  return q;
}

}  // namespace

Pose action_pose(const Actor& a, const Style& s, const ActionParams& p, double tau) {
  const float x = std::clamp(float(tau / p.duration), 0.0f, 1.0f);
  const int d = dominant(s);
  const Moment m{s, p, tau, x, s.amplitude, d, side_of(d)};
  switch (p.action) {
    case Action::Standing: return standing(a, m, look_around);
    case Action::HandWaving: return standing(a, m, wave_hand);
    case Action::Pointing: return standing(a, m, point);
    case Action::SittingDown: return sit_transition(a, s, p, tau, true);
    case Action::GettingUp: return sit_transition(a, s, p, tau, false);
    case Action::Walking:
    case Action::Jogging:
    case Action::Running: return gait(a, s, p, tau);
    case Action::Crouching:
      return crouch_transition(a, s, p, tau, smoothstep(0.05f, std::max(0.3f, p.t_in + 0.25f), x));
    case Action::StandingUp:
      return crouch_transition(a, s, p, tau, 1.0f - smoothstep(std::min(0.6f, p.t_out - 0.3f), 0.95f, x));
    case Action::PickUp: return pick_up(a, m);
    case Action::CheckWatch: return standing(a, m, check_watch);
    case Action::CrossArms: return standing(a, m, cross_arms);
    case Action::ScratchHead: return standing(a, m, scratch_head);
    case Action::Kick: return standing(a, m, kick);
    case Action::Punch: return standing(a, m, punch);
    case Action::TurnAround: return standing(a, m, turn_around);
    case Action::ThrowBottomUp: return standing(a, m, throw_bottom_up);
    case Action::ThrowOverHead: return standing(a, m, throw_over_head);
    case Action::Falling: return fall_pose(a, s, p, tau);
    case Action::Lying: return lying_pose(a, s, p, tau);
    case Action::LyingDown: return lie_down_pose(a, s, p, tau);
    case Action::Rising: return rising_pose(a, s, p, tau);
    case Action::kCount: break;
  }
  return Pose{};
}

}  // namespace actiond::sim
