#include "actiond/sim/scene_builder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace actiond::sim {

using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

constexpr float kPi = 3.14159265358979f;

Material furniture_material(Rng& rng) {
  Material m;
  const Vector3f woods[] = {Vector3f(0.55f, 0.38f, 0.22f), Vector3f(0.35f, 0.22f, 0.12f), Vector3f(0.75f, 0.6f, 0.42f),
                            Vector3f(0.25f, 0.25f, 0.28f), Vector3f(0.6f, 0.62f, 0.65f)};
  m.base = woods[rng.uniform_int(0, 4)];
  m.second = m.base * 0.75f;
  m.pattern = rng.chance(0.6) ? Pattern::Wood : Pattern::Plain;
  m.scale = 0.08f;
  return m;
}

Vector2f rot(float yaw, Vector2f v) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

// The smallest distance at which a person of height h_person standing on the floor fits the
// vertical field of view (feet and head, with a margin) for a camera at height h tilted down.
float fit_distance(const CameraIntrinsics& k, float h, float tilt, float h_person) {
  const float half = std::atan(float(k.cy / k.fy)) - 0.04f;
  for (float d = 1.0f; d < 8.0f; d += 0.05f) {
    const float feet = std::atan2(h, d), head = std::atan2(h_person + 0.06f - h, d);
    if (feet < tilt + half && head < half - tilt) return d;
  }
  return 8.0f;
}

}  // namespace

Session make_session(uint64_t seed, int actor_index, const CameraIntrinsics& k) {
  Session s;
  Rng rng(mix_seed(seed, 0xAC7, uint64_t(actor_index)));
  char name[16];
  std::snprintf(name, sizeof name, "a%02d", actor_index + 1);
  s.actor = random_actor(rng, name);
  s.style = random_style(rng, s.actor);
  s.base.camera.intrinsics = k;
  random_room(s.base, rng, float(rng.uniform(5.5, 7.5)), float(rng.uniform(2.5, 3.5)));
  s.rig_height = float(rng.uniform(1.0, 2.5));
  s.rig_tilt = std::clamp(std::atan2(s.rig_height - 0.9f, 3.0f) + float(rng.uniform(-0.05, 0.05)), 0.0f, 0.52f);
  // Furniture off to the sides: a table with a chair, a cabinet by the back wall.
  const float side = rng.chance(0.5) ? 1.0f : -1.0f;
  const Material m = furniture_material(rng);
  const Vector2f table(side * float(rng.uniform(1.7, 2.3)), float(rng.uniform(2.5, 4.5)));
  add_table(s.base.furniture, table, kPi / 2 + float(rng.uniform(-0.2, 0.2)), m);
  add_chair(s.base.furniture, table + Vector2f(-side * 0.75f, 0.1f), side > 0 ? 0.0f : kPi, 0.45f, m);
  add_cabinet(s.base.furniture, Vector2f(-side * float(rng.uniform(1.0, 2.0)), s.base.room.y_max - 0.25f), 0.0f,
              furniture_material(rng));
  return s;
}

Scene make_clip(const Session& session, Action action, uint64_t clip_seed) {
  Rng rng(clip_seed);
  Scene sc = session.base;
  sc.camera = random_rig(rng, session.base.camera.intrinsics, session.rig_height, session.rig_tilt);
  const CameraIntrinsics& k = sc.camera.intrinsics;
  const float dmin = std::max(2.0f, fit_distance(k, sc.camera.height, sc.camera.tilt, session.actor.height));
  const float d = float(rng.uniform(dmin, std::max(4.0f, dmin + 0.3f)));
  const Vector2f fwd(-std::sin(sc.camera.yaw), std::cos(sc.camera.yaw));
  const Vector2f right(fwd.y(), -fwd.x());
  const Vector2f spot = d * fwd + float(rng.uniform(-0.15, 0.15)) * right;

  Person p;
  p.id = 1;
  p.actor = session.actor;
  p.style = session.style;
  ActionSegment seg;
  seg.params = random_action_params(action, rng, p.style, p.actor);
  if (is_locomotion(action)) {
    // Across the view, centred on the spot at mid-clip; long enough to cross most of the view.
    const float width = 2.0f * d * float(k.cx / k.fx);
    const float v = seg.params.travel_speed;
    seg.params.duration = std::clamp(double(width * rng.uniform(0.7, 1.1) / v), 1.0, 6.0);
    const float dir = std::atan2(right.y(), right.x()) + (rng.chance(0.5) ? 0.0f : kPi) +
                      float(rng.uniform(-0.6, 0.6));
    seg.heading = dir;
    p.timeline.push_back(seg);
    const Pose mid = p.segment_pose(0, seg.params.duration / 2);
    p.timeline[0].origin = spot - Vector2f(mid.root.x(), mid.root.y());
  } else {
    // Facing the camera, more or less (sometimes side on).
    const float to_cam = std::atan2(-spot.y(), -spot.x());
    seg.heading = to_cam + float(rng.uniform(-1.0, 1.0));
    seg.origin = spot;
    const Material m = session.base.furniture.empty() ? Material{} : session.base.furniture.front().material;
    const ActionParams& ap = seg.params;
    const bool off_chair = action == Action::Falling && ap.fall_from == uint8_t(FallStart::Sitting);
    if (action == Action::SittingDown || action == Action::GettingUp || off_chair) {
      const Vector2f c = spot + rot(seg.heading, chair_position(p.actor, seg.params));
      add_chair(sc.furniture, c, seg.heading, seg.params.seat_height, m);
    }
    const bool on_sofa = (action == Action::LyingDown || action == Action::Lying || action == Action::Rising) &&
                         ap.surface > 0;
    if (on_sofa) add_sofa(sc.furniture, spot + rot(seg.heading, sofa_position(p.actor, ap)), seg.heading, ap.surface, m);
    p.timeline.push_back(seg);
  }
  sc.people.push_back(std::move(p));
  sc.duration = sc.people[0].timeline[0].params.duration;
  return sc;
}

// ---------------------------------------------------------------------------------------------

ScenePlanner::ScenePlanner(uint64_t seed, int people, std::vector<Action> actions, const CameraIntrinsics& k,
                           bool in_view, double falls_per_min)
    : actions_(std::move(actions)), in_view_(in_view), falls_per_min_(falls_per_min) {
  Rng rng(mix_seed(seed, 0x5CE4E));
  scene_.camera.intrinsics = k;
  random_room(scene_, rng, float(rng.uniform(6.5, 8.5)), float(rng.uniform(3.0, 4.0)));
  // in_view: a camera box up on a wall (1.8-2.5 m); the same one draw either way, so the rest of the scene does not change with the flag.
  const float h = float(in_view ? rng.uniform(1.8, 2.5) : rng.uniform(1.0, 2.5));
  // in_view aims at the chest 3 m away (the whole person then fits from about 2.4 m on), else low.
  const float aim = in_view ? std::atan2(h - 1.0f, 3.0f) : std::atan2(h - 0.3f, 3.5f);
  const float tilt = std::clamp(aim + float(rng.uniform(-0.08, 0.08)), 0.0f, 0.52f);
  scene_.camera = random_rig(rng, k, h, tilt);
  const Room& room = scene_.room;
  view_near_ = fit_distance(k, h, tilt, 1.95f);
  const Material m = furniture_material(rng);
  // A table by a side wall, a cabinet at the back, one chair per person around the room.
  const float side = rng.chance(0.5) ? 1.0f : -1.0f;
  const Vector2f table(side > 0 ? room.x_max - 0.6f : room.x_min + 0.6f, float(rng.uniform(2.5, 4.5)));
  add_table(scene_.furniture, table, kPi / 2, m);
  obstacles_.push_back({table.x(), table.y(), 0.9f});
  const Vector2f cab(float(rng.uniform(room.x_min + 1.0, room.x_max - 1.0)), room.y_max - 0.25f);
  add_cabinet(scene_.furniture, cab, 0.0f, furniture_material(rng));
  obstacles_.push_back({cab.x(), cab.y(), 0.7f});
  if (in_set(Action::LyingDown)) {
    // A free-standing sofa on the side away from the table, its front to the camera, so that
    // a person lying on it is seen lengthwise (what a fall detector must not take for a fall).
    has_sofa_ = true;
    sofa_.seat = Vector2f(-side * float(rng.uniform(0.9, 1.5)), float(rng.uniform(3.0, std::min(4.6f, room.y_max - 1.4f))));
    sofa_.yaw = -kPi / 2 + float(rng.uniform(-0.35, 0.35));
    sofa_.seat_height = float(rng.uniform(0.40, 0.48));
    add_sofa(scene_.furniture, sofa_.seat, sofa_.yaw, sofa_.seat_height, furniture_material(rng));
    obstacles_.push_back({sofa_.seat.x(), sofa_.seat.y(), 1.3f});
  }
  for (int i = 0; i < people; ++i) {
    for (int tries = 0; tries < 50; ++tries) {
      const Vector2f c(float(rng.uniform(room.x_min + 0.8, room.x_max - 0.8)), float(rng.uniform(1.6, std::min(5.0f, room.y_max - 1.0f))));
      bool ok = true;
      for (const auto& o : obstacles_) ok = ok && (c - o.head<2>()).norm() > o.z() + 0.9f;
      if (in_view_) ok = ok && wholly_in_view(c);
      if (!ok && tries < 49) continue;
      const float yaw = std::atan2(-c.y() + 0.5f, -c.x()) + float(rng.uniform(-0.8, 0.8));  // roughly towards the camera
      const float seat_h = float(rng.uniform(0.42, 0.48));
      add_chair(scene_.furniture, c, yaw, seat_h, m);
      chairs_.push_back({c, yaw, seat_h});
      obstacles_.push_back({c.x(), c.y(), 0.45f});
      break;
    }
  }
  for (int i = 0; i < people; ++i) {
    Person p;
    p.id = uint16_t(i + 1);
    Rng prng(mix_seed(seed, 0x9E0, uint64_t(i)));
    char name[16];
    std::snprintf(name, sizeof name, "p%02d", i + 1);
    p.actor = random_actor(prng, name);
    p.style = random_style(prng, p.actor);
    scene_.people.push_back(std::move(p));
    PersonState st;
    st.rng.reseed(prng.next());
    st.pos = random_spot(st.rng);
    st.heading = float(st.rng.uniform(-kPi, kPi));
    st.chair = i < int(chairs_.size()) ? i : -1;
    st.fall_rng.reseed(mix_seed(seed, 0xFA11, uint64_t(i)));
    if (falls_per_min_ > 0) st.next_fall = 3.0 + -60.0 / falls_per_min_ * std::log(1.0 - st.fall_rng.uniform());
    // Some people start a little later (they walk in).
    st.cursor = 0;
    state_.push_back(st);
  }
}

Vector2f ScenePlanner::random_spot(Rng& rng) const {
  const Room& r = scene_.room;
  for (int tries = 0;; ++tries) {
    const Vector2f p(float(rng.uniform(r.x_min + 0.5, r.x_max - 0.5)), float(rng.uniform(0.9, r.y_max - 0.6)));
    bool ok = true;
    for (const auto& o : obstacles_) ok = ok && (p - o.head<2>()).norm() > o.z() + 0.35f;
    if (in_view_) ok = ok && wholly_in_view(p);
    if (ok || tries > (in_view_ ? 300 : 30)) return p;
  }
}

// Inside the horizontal field of view with room for the arms (0.5 m), far enough for the tallest
// actor's head and feet, and near enough (4.3 m ahead) that the feet stay within the sensor's
// 5 m range from a camera up to 2.5 m high; the view region is convex, so a straight walk between two such
// spots stays in view.
bool ScenePlanner::wholly_in_view(const Vector2f& p) const {
  const CameraRig& cam = scene_.camera;  // at the world's origin, looking along its yaw
  const Vector2f fwd(-std::sin(cam.yaw), std::cos(cam.yaw)), right(fwd.y(), -fwd.x());
  const float ahead = p.dot(fwd), side = std::abs(p.dot(right));
  const float half = float(cam.intrinsics.cx / cam.intrinsics.fx);
  return ahead >= view_near_ && ahead <= std::max(view_near_ + 1.0f, 4.3f) && side <= ahead * half - 0.5f;
}

bool ScenePlanner::in_set(Action a) const { return std::find(actions_.begin(), actions_.end(), a) != actions_.end(); }

void ScenePlanner::plan_until(double t) { extend(scene_, t); }

void ScenePlanner::extend(Scene& scene, double t) {
  for (size_t i = 0; i < state_.size(); ++i)
    while (state_[i].cursor < t) {
      const size_t before = scene_.people[i].timeline.size();
      plan_one(i);
      if (&scene != &scene_)
        for (size_t k = before; k < scene_.people[i].timeline.size(); ++k)
          scene.people[i].timeline.push_back(scene_.people[i].timeline[k]);
    }
}

void ScenePlanner::plan_one(size_t i) {
  PersonState& st = state_[i];
  Person& person = scene_.people[i];
  Rng& rng = st.rng;
  auto push = [&](ActionSegment seg) {
    seg.start = st.cursor;
    seg.params.clock = st.cursor;
    person.timeline.push_back(seg);
    const Pose end = person.segment_pose(person.timeline.size() - 1, seg.params.duration);
    st.cursor = seg.end();
    st.pos = {end.root.x(), end.root.y()};
    st.heading = std::remainder(end.yaw, 2 * kPi);
    st.posture = posture_after(seg.params.action);
    st.last = seg.params;
    st.last_origin = seg.origin;
    st.last_heading = seg.heading;
  };
  auto locomote = [&](Action a, Vector2f target) {
    ActionSegment seg;
    seg.params = random_action_params(a, rng, person.style, person.actor);
    seg.params.curvature = 0;
    const double ramp = a == Action::Walking ? 0.5 : 0.8;
    seg.params.t_in = float(ramp);
    const Vector2f d = target - st.pos;
    const float dist = d.norm();
    seg.params.duration = std::clamp(dist / seg.params.travel_speed + ramp, 2 * ramp + 0.2, 12.0);
    seg.origin = st.pos;
    seg.heading = std::atan2(d.y(), d.x());
    seg.blend = 0.5;
    push(seg);
  };

  // Lying: after a fall or lying down, lie still for a while, then get up.
  if (st.posture == Posture::Lying) {
    const bool after_fall = st.last.action == Action::Falling;
    ActionSegment seg;
    seg.params = st.last;
    seg.params.action = st.last.action == Action::Lying ? Action::Rising : Action::Lying;
    const ActionParams fresh = random_action_params(seg.params.action, rng, person.style, person.actor);
    seg.params.duration = seg.params.action == Action::Rising
                              ? fresh.duration
                              : (after_fall ? rng.uniform(5.0, 20.0) : rng.uniform(10.0, 40.0));
    seg.origin = st.last_origin;
    seg.heading = st.last_heading;
    seg.blend = 0.3;
    push(seg);
    return;
  }
  if (st.cursor >= st.next_fall && plan_fall(i)) return;
  // Postures that must be left first.
  if (st.posture == Posture::Seated || st.posture == Posture::Crouched) {
    ActionSegment seg;
    seg.params = st.last;
    seg.params.action = st.posture == Posture::Seated ? Action::GettingUp : Action::StandingUp;
    const ActionParams fresh = random_action_params(seg.params.action, rng, person.style, person.actor);
    seg.params.duration = fresh.duration;
    seg.params.t_out = fresh.t_out;
    seg.origin = st.last_origin;
    seg.heading = st.last_heading;
    seg.blend = 0;
    push(seg);
    return;
  }
  std::vector<Action> choices;
  std::vector<double> weights;
  for (Action a : actions_) {
    if (posture_before(a) != Posture::Standing) continue;
    if (a == Action::Falling) continue;  // falls come from falls_per_min, never as a chosen action
    if (a == Action::LyingDown && (!has_sofa_ || !in_set(Action::Walking))) continue;
    if (a == Action::SittingDown && (!in_set(Action::GettingUp) || st.chair < 0 || !in_set(Action::Walking))) continue;
    if (a == Action::Crouching && !in_set(Action::StandingUp)) continue;
    choices.push_back(a);
    weights.push_back(is_locomotion(a) ? 2.0 : 1.0);
  }
  if (choices.empty()) choices.push_back(Action::Standing), weights.push_back(1.0);
  double total = 0;
  for (double w : weights) total += w;
  double r = rng.uniform() * total;
  size_t c = 0;
  while (c + 1 < choices.size() && r >= weights[c]) r -= weights[c++];
  const Action a = choices[c];

  if (a == Action::LyingDown && plan_sofa(i, a)) return;
  if (a == Action::SittingDown) {
    const Chair& ch = chairs_[size_t(st.chair)];
    ActionSegment seg;
    seg.params = random_action_params(a, rng, person.style, person.actor);
    seg.params.seat_height = ch.seat_height;
    seg.heading = ch.yaw;
    seg.origin = ch.seat - rot(ch.yaw, chair_position(person.actor, seg.params));
    if ((seg.origin - st.pos).norm() > 0.3f) locomote(Action::Walking, seg.origin);
    seg.blend = 0.8;
    push(seg);
    return;
  }
  if (is_locomotion(a)) {
    const float min_dist = a == Action::Walking ? 1.5f : a == Action::Jogging ? 3.0f : 4.0f;
    Vector2f target = random_spot(rng);
    for (int tries = 0; tries < 20 && (target - st.pos).norm() < min_dist; ++tries) target = random_spot(rng);
    locomote(a, target);
    return;
  }
  ActionSegment seg;
  seg.params = random_action_params(a, rng, person.style, person.actor);
  seg.origin = st.pos;
  // Face roughly towards the middle of the room between actions, as people do.
  seg.heading = st.heading;
  seg.blend = 0.4;
  push(seg);
}

// Appends one segment to person i's timeline and moves the planning state to its end.
void ScenePlanner::append(size_t i, ActionSegment seg) {
  PersonState& st = state_[i];
  Person& person = scene_.people[i];
  seg.start = st.cursor;
  seg.params.clock = st.cursor;
  person.timeline.push_back(seg);
  const Pose end = person.segment_pose(person.timeline.size() - 1, seg.params.duration);
  st.cursor = seg.end();
  st.pos = {end.root.x(), end.root.y()};
  st.heading = std::remainder(end.yaw, 2 * kPi);
  st.posture = posture_after(seg.params.action);
  st.last = seg.params;
  st.last_origin = seg.origin;
  st.last_heading = seg.heading;
}

bool ScenePlanner::landing_free(const Vector2f& origin, float heading, uint8_t dir) const {
  // Where the head lands, about a body length from the feet in the fall's direction.
  const float side = dir == uint8_t(FallDirection::Left) ? 1.0f : dir == uint8_t(FallDirection::Right) ? -1.0f : 0.0f;
  const float ahead = dir == uint8_t(FallDirection::Forwards) ? 1.0f : dir == uint8_t(FallDirection::Backwards) ? -1.0f : 0.0f;
  const Room& r = scene_.room;
  for (float reach : {0.9f, 1.8f}) {
    const Vector2f p = origin + rot(heading, Vector2f(ahead * reach, side * reach));
    if (p.x() < r.x_min + 0.3f || p.x() > r.x_max - 0.3f || p.y() < 0.5f || p.y() > r.y_max - 0.3f) return false;
    for (const auto& o : obstacles_)
      if ((p - o.head<2>()).norm() < o.z() + 0.2f) return false;
    if (in_view_) {  // the body lands in the image too (a little margin, within the sensor's range)
      const CameraRig& cam = scene_.camera;
      const Vector2f fwd(-std::sin(cam.yaw), std::cos(cam.yaw)), right(fwd.y(), -fwd.x());
      const float ahead = p.dot(fwd), across = std::abs(p.dot(right));
      if (ahead < 1.2f || ahead > 4.6f || across > ahead * float(cam.intrinsics.cx / cam.intrinsics.fx) - 0.3f) return false;
    }
  }
  return true;
}

// A fall of person i now, from the posture it is in: off its chair when seated, else from
// standing or from a walk (a trip); then it lies (plan_one) and gets up. False when no way to
// fall fits the room here (the fall is tried again at the next action).
bool ScenePlanner::plan_fall(size_t i) {
  PersonState& st = state_[i];
  Person& person = scene_.people[i];
  Rng& rng = st.fall_rng;
  if (st.posture == Posture::Crouched) return false;
  ActionSegment fall;
  fall.params = random_action_params(Action::Falling, rng, person.style, person.actor);
  ActionParams& f = fall.params;
  const bool seated = st.posture == Posture::Seated;
  if (seated) {
    f.fall_from = uint8_t(FallStart::Sitting);
    f.seat_height = st.last.seat_height;
    if (f.fall_dir == uint8_t(FallDirection::Backwards)) f.fall_dir = uint8_t(FallDirection::Forwards);
    fall.origin = st.last_origin;
    fall.heading = st.last_heading;
    bool found = false;
    for (uint8_t d : {f.fall_dir, uint8_t(FallDirection::Forwards), uint8_t(FallDirection::Left), uint8_t(FallDirection::Right)})
      if (!found && landing_free(fall.origin, fall.heading, d)) f.fall_dir = d, found = true;
    if (!found) return false;
    fall.blend = 0.3;
  } else {
    if (f.fall_from == uint8_t(FallStart::Sitting)) f.fall_from = uint8_t(FallStart::Standing);
    bool found = false;
    const uint8_t drawn = f.fall_dir;
    for (int tries = 0; tries < 16 && !found; ++tries) {
      f.fall_dir = uint8_t((drawn + tries) % 4);  // the drawn direction first, then the others
      if (f.fall_from == uint8_t(FallStart::Walking)) {
        // A walk towards a spot, cut short by a trip 1.5-4 s in.
        const Vector2f target = random_spot(rng);
        const Vector2f d = target - st.pos;
        if (d.norm() < 1.0f) continue;
        fall.heading = std::atan2(d.y(), d.x());
        const float walked = float(std::min<double>(d.norm() * 0.7, f.travel_speed * rng.uniform(1.5, 4.0)));
        fall.origin = st.pos + rot(fall.heading, Vector2f(walked, 0));
      } else {
        fall.origin = st.pos;
        // About the way the person faces; after four misses, any way (they turn as they fall).
        fall.heading = st.heading + float(tries < 4 ? rng.uniform(-0.5, 0.5) : rng.uniform(-kPi, kPi));
      }
      found = landing_free(fall.origin, fall.heading, f.fall_dir);
    }
    if (!found) return false;
    if (f.fall_from == uint8_t(FallStart::Walking)) {
      ActionSegment walk;
      walk.params = random_action_params(Action::Walking, rng, person.style, person.actor);
      walk.params.curvature = 0;
      walk.params.travel_speed = f.travel_speed;
      walk.params.freq = f.freq;
      walk.params.t_in = 0.5f;
      walk.params.sustain = true;
      // The walk's length follows from the distance at a ramp-up of 0.5 s (travelled(): R / 2 lost).
      const float dist = (fall.origin - st.pos).norm();
      walk.params.duration = dist / f.travel_speed + 0.25;
      walk.origin = st.pos;
      walk.heading = fall.heading;
      walk.blend = 0.5;
      append(i, walk);
      fall.origin = st.pos;  // where the walk really ended
      f.phase0 = gait_phase_at_end(walk.params);
      f.fall_start = 0.1f;
      fall.blend = 0.1;
    } else {
      fall.blend = 0.3;
    }
  }
  append(i, fall);
  st.next_fall = st.cursor + 5.0 - 60.0 / falls_per_min_ * std::log(1.0 - rng.uniform());
  return true;
}

// Person i walks to the sofa and lies down on it, when nobody else lies there meanwhile.
bool ScenePlanner::plan_sofa(size_t i, Action a) {
  PersonState& st = state_[i];
  Person& person = scene_.people[i];
  Rng& rng = st.rng;
  const double from = st.cursor, to = st.cursor + 60.0;
  for (const auto& [b, e] : sofa_busy_)
    if (b < to && from < e) return false;
  ActionSegment seg;
  seg.params = random_action_params(a, rng, person.style, person.actor);
  seg.params.surface = sofa_.seat_height;
  seg.params.seat_height = sofa_.seat_height;
  seg.heading = sofa_.yaw;
  seg.origin = sofa_.seat - rot(sofa_.yaw, sofa_position(person.actor, seg.params));
  if ((seg.origin - st.pos).norm() > 0.3f) {
    ActionSegment walk;
    walk.params = random_action_params(Action::Walking, rng, person.style, person.actor);
    walk.params.curvature = 0;
    walk.params.t_in = 0.5f;
    const Vector2f d = seg.origin - st.pos;
    walk.params.duration = std::clamp(d.norm() / walk.params.travel_speed + 0.5, 1.2, 12.0);
    walk.origin = st.pos;
    walk.heading = std::atan2(d.y(), d.x());
    walk.blend = 0.5;
    append(i, walk);
  }
  seg.blend = 0.8;
  append(i, seg);
  sofa_busy_.push_back({from, st.cursor + 50.0});  // lying 10-40 s and rising follow
  return true;
}

}  // namespace actiond::sim
