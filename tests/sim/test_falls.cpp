// Falls, lying and the sofa: the body tips about its feet and reaches the floor in 0.5-1.5 s,
// lies still (breathing) low on the floor or at sofa height, gets up again, and scenes chain them.
#include "actiond/sim/actions.hpp"
#include "actiond/sim/body.hpp"
#include "actiond/sim/scene.hpp"
#include "actiond/sim/scene_builder.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

using namespace actiond::sim;

namespace {

struct Faller {
  Actor a;
  Style s;
  ActionParams p;
  Faller(Action act, uint64_t seed) {
    Rng rng(seed);
    a = random_actor(rng, "a");
    s = random_style(rng, a);
    p = random_action_params(act, rng, s, a);
  }
  BodyState at(double tau) const { return forward_kinematics(a, action_pose(a, s, p, tau)); }
  float top(double tau) const {
    const BodyState st = at(tau);
    float z = -1;
    for (const auto& j : st.joint) z = std::max(z, j.z());
    return z;
  }
};

}  // namespace

TEST_CASE("a fall tips the body about its feet onto the floor in 0.5-1.5 s, in every direction and from every start") {
  std::set<int> dirs, starts;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    Faller f(Action::Falling, seed * 7 + 1);
    INFO("seed ", seed, " ", std::string(fall_direction_name(f.p.fall_dir)), " from ",
         std::string(fall_start_name(f.p.fall_from)));
    dirs.insert(f.p.fall_dir), starts.insert(f.p.fall_from);
    const bool seated = f.p.fall_from == uint8_t(FallStart::Sitting);
    CHECK(f.p.fall_time >= 0.5f);
    CHECK(f.p.fall_time <= 1.5f);
    // Upright (or seated) before, down after.
    CHECK(f.at(0).joint[Head].z() > (seated ? 1.0f : 1.3f));
    const double down_t = f.p.fall_start + f.p.fall_time;
    CHECK(f.top(down_t) < 0.62f);  // the highest joint: the upper hand of a body on its side
    CHECK(f.top(f.p.duration) < 0.62f);
    // The head is above 1 m for most of the fall (a pendulum accelerates): half-way through
    // the fall time it is still high.
    CHECK(f.at(f.p.fall_start + 0.4 * f.p.fall_time).joint[Head].z() > 0.9f);
    // Nothing goes through the floor, and the feet stay near where they stood (from standing).
    float lowest = 1, feet_moved = 0;
    const Eigen::Vector3f feet0 = f.at(f.p.fall_start).joint[AnkleLeft];
    for (double t = 0; t <= f.p.duration; t += 1.0 / 60) {
      const BodyState st = f.at(t);
      lowest = std::min(lowest, lowest_point(f.a, st));
      feet_moved = std::max(feet_moved, (st.joint[AnkleLeft] - feet0).head<2>().norm());
    }
    CHECK(lowest > -0.005f);
    if (f.p.fall_from == uint8_t(FallStart::Standing)) CHECK(feet_moved < 0.35f);
  }
  CHECK(dirs.size() == 4);
  CHECK(starts.size() == 3);
}

TEST_CASE("lying is still but breathing, low on the floor or at sofa height, and rising ends standing") {
  int floor = 0, sofa = 0;
  for (uint64_t seed = 1; seed <= 16; ++seed) {
    Faller l(Action::Lying, seed * 13 + 5);
    INFO("seed ", seed, " surface ", l.p.surface);
    float moved = 0, chest_moved = 0;
    const BodyState s0 = l.at(0);
    for (double t = 0; t <= l.p.duration; t += 0.1) {
      const BodyState st = l.at(t);
      for (int j : {HipCenter, KneeLeft, AnkleLeft}) moved = std::max(moved, (st.joint[j] - s0.joint[j]).norm());
      chest_moved = std::max(chest_moved, (st.joint[ShoulderCenter] - s0.joint[ShoulderCenter]).norm());
    }
    CHECK(moved < 0.03f);        // still
    CHECK(chest_moved > 0.002f);  // but breathing
    if (l.p.surface > 0) {
      ++sofa;
      CHECK(lowest_point(l.a, s0) == doctest::Approx(l.p.surface).epsilon(0.05));
      CHECK(l.top(0) > 0.6f);
    } else {
      ++floor;
      CHECK(lowest_point(l.a, s0) == doctest::Approx(0.0).epsilon(0.01));
      CHECK(l.top(0) < 0.62f);
    }
    Faller r(Action::Rising, seed * 13 + 5);  // the same draws: the same lying pose
    CHECK((r.at(0).joint[HipCenter] - s0.joint[HipCenter]).norm() < 0.08f);
    CHECK(r.at(r.p.duration).joint[Head].z() > 0.85f * r.a.height);
  }
  CHECK(floor > 2);
  CHECK(sofa > 2);
}

TEST_CASE("scenes with falls chain falling, lying and rising; the fall-free scene lies on its sofa") {
  ScenePlanner falls(21, 2, action_set("thesis6"), actiond::CameraIntrinsics{}, false, 2.0);
  falls.plan_until(180);
  int n_falls = 0;
  std::set<uint8_t> from;
  for (const Person& p : falls.scene().people) {
    for (size_t i = 0; i + 2 < p.timeline.size(); ++i) {
      if (p.timeline[i].params.action != Action::Falling) continue;
      ++n_falls;
      from.insert(p.timeline[i].params.fall_from);
      CHECK(p.timeline[i + 1].params.action == Action::Lying);
      CHECK(p.timeline[i + 2].params.action == Action::Rising);
      CHECK(p.timeline[i + 1].params.duration >= 5.0);
      // Lying continues where the fall ended.
      const double t = p.timeline[i + 1].start + 0.5;
      CHECK((p.pose(t).root - p.pose(p.timeline[i].end() - 0.01).root).norm() < 0.05f);
    }
    float vmax = 0;
    BodyState prev = forward_kinematics(p.actor, p.pose(0));
    for (double t = 1.0 / 60; t < 180; t += 1.0 / 60) {
      const BodyState cur = forward_kinematics(p.actor, p.pose(t));
      for (int j = 0; j < kJointCount; ++j) vmax = std::max(vmax, (cur.joint[j] - prev.joint[j]).norm() * 60.0f);
      prev = cur;
    }
    CHECK(vmax < 16.0f);
  }
  CHECK(n_falls >= 4);  // 2 per minute and person over 3 minutes, less the time lying
  CHECK(from.size() >= 2);

  ScenePlanner free(31, 2, action_set("fallfree"), actiond::CameraIntrinsics{});
  free.plan_until(300);
  std::set<std::string> seen;
  for (const Person& p : free.scene().people)
    for (double t = 0; t < 300; t += 0.5) seen.insert(p.action_at(t));
  CHECK(seen.count("falling") == 0);
  CHECK(seen.count("lying_down") == 1);
  CHECK(seen.count("lying") == 1);
  CHECK(seen.count("rising") == 1);
  CHECK(seen.count("sitting_down") == 1);
  CHECK(seen.count("pick_up") == 1);
  // The sofa is drawn: furniture with a 2.2 m long seat.
  CHECK(std::any_of(free.scene().furniture.begin(), free.scene().furniture.end(),
                    [](const Box& b) { return std::abs(b.half.y() - 1.1f) < 1e-3f; }));
}
