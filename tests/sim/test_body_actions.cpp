// The body model and the actions: labels, proportions, ground contact, plausible kinematics.
#include "actiond/core/error.hpp"
#include "actiond/sim/actions.hpp"
#include "actiond/sim/body.hpp"
#include "actiond/sim/scene.hpp"
#include "actiond/sim/scene_builder.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>

using namespace actiond::sim;

TEST_CASE("action labels and sets are the shared strings") {
  const char* expected[] = {"standing",    "hand_waving", "sitting_down", "getting_up",   "pointing",
                            "walking",     "jogging",     "running",      "crouching",    "standing_up",
                            "check_watch", "cross_arms",  "scratch_head", "kick",         "punch",
                            "turn_around", "pick_up",     "throw_bottom_up", "throw_over_head",
                            "falling",     "lying",       "lying_down",   "rising"};
  REQUIRE(kActionCount == 23);
  for (int i = 0; i < kActionCount; ++i) {
    CHECK(std::string(action_label(Action(i))) == expected[i]);
    CHECK(parse_action(expected[i]) == Action(i));
  }
  CHECK(action_set("thesis6").size() == 6);
  CHECK(action_set("globalcues").size() == 7);
  CHECK(action_set("ias15").size() == 15);
  CHECK(action_set("falls").size() == 4);
  CHECK(action_set("fallfree").size() == 10);
  CHECK(action_set("all").size() == 23);
  CHECK(action_set("kick,punch").size() == 2);
  CHECK_THROWS_AS(action_set("dancing"), actiond::InputError);
  CHECK_THROWS_WITH(action_set("thesis7"), doctest::Contains("thesis7"));
}

TEST_CASE("actors vary within the documented ranges") {
  Rng rng(7);
  float hmin = 9, hmax = 0;
  int right = 0;
  for (int i = 0; i < 200; ++i) {
    const Actor a = random_actor(rng, "x");
    hmin = std::min(hmin, a.height), hmax = std::max(hmax, a.height);
    CHECK(a.girth >= 0.85f);
    CHECK(a.girth <= 1.3f);
    right += a.right_handed;
  }
  CHECK(hmin >= 1.5f);
  CHECK(hmax <= 1.95f);
  CHECK(hmax - hmin > 0.35f);
  CHECK(right > 140);
  CHECK(right < 200);
}

TEST_CASE("a standing body has its head at the top and its soles on the floor") {
  Rng rng(3);
  const Actor a = random_actor(rng, "a");
  const Style s = random_style(rng, a);
  ActionParams p = random_action_params(Action::Standing, rng, s, a);
  const Pose pose = action_pose(a, s, p, 1.0);
  const BodyState st = forward_kinematics(a, pose);
  CHECK(sole_height(a, st) == doctest::Approx(0.0).epsilon(1e-4));
  CHECK(st.joint[Head].z() == doctest::Approx(0.935 * a.height).epsilon(0.04));
  CHECK(st.joint[HipCenter].z() == doctest::Approx(a.hip_height()).epsilon(0.04));
  CHECK(st.joint[ShoulderLeft].y() > st.joint[ShoulderRight].y());  // facing +x, left is +y
  CHECK(std::abs(st.joint[AnkleLeft].z() - a.ankle_height()) < 0.02f);
}

namespace {
struct Performer {
  Actor a;
  Style s;
  ActionParams p;
  Performer(Action act, uint64_t seed) {
    Rng rng(seed);
    a = random_actor(rng, "a");
    a.right_handed = true;
    s = random_style(rng, a);
    p = random_action_params(act, rng, s, a);
  }
  BodyState at(double tau) const { return forward_kinematics(a, action_pose(a, s, p, tau)); }
};
}  // namespace

TEST_CASE("gestures move the documented limb") {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    Performer w(Action::HandWaving, seed);
    const BodyState mid = w.at(w.p.duration / 2);
    CHECK(mid.joint[HandRight].z() > mid.joint[ShoulderRight].z());  // right hand up
    CHECK(mid.joint[HandLeft].z() < mid.joint[HipCenter].z() + 0.1f);
    Performer pt(Action::Pointing, seed);
    const BodyState pm = pt.at(pt.p.duration / 2);
    const Eigen::Vector3f arm = pm.joint[HandRight] - pm.joint[ShoulderRight];
    CHECK(arm.norm() > 0.9f * (pt.a.upper_arm() + pt.a.forearm()));  // straight arm
    CHECK(std::abs(arm.z()) < 0.5f * arm.norm());                      // roughly horizontal
    Performer sc(Action::ScratchHead, seed);
    const BodyState sm = sc.at(sc.p.duration / 2);
    CHECK((sm.joint[HandRight] - sm.joint[Head]).norm() < 0.25f);
    Performer cw(Action::CheckWatch, seed);
    const BodyState cm = cw.at(cw.p.duration / 2);
    CHECK(cm.joint[WristLeft].z() > cm.joint[Spine].z());  // the watch comes up in front of the chest
    Performer k(Action::Kick, seed);
    float best = -1;
    for (double t = 0; t < k.p.duration; t += 0.02) best = std::max(best, k.at(t).joint[AnkleRight].z());
    CHECK(best > 0.35f);
  }
}

TEST_CASE("sitting down ends on the seat, getting up ends standing, feet stay planted") {
  Performer sd(Action::SittingDown, 11);
  const BodyState s0 = sd.at(0), s1 = sd.at(sd.p.duration);
  CHECK(s1.joint[HipCenter].z() == doctest::Approx(sd.p.seat_height + 0.057f * sd.a.height).epsilon(0.02));
  CHECK((s1.joint[AnkleLeft] - s0.joint[AnkleLeft]).norm() < 0.03f);
  CHECK(s0.joint[HipCenter].z() == doctest::Approx(sd.a.hip_height()).epsilon(0.02));
  Performer gu(Action::GettingUp, 11);
  CHECK(gu.at(0).joint[HipCenter].z() < 0.75f * gu.a.hip_height());
  CHECK(gu.at(gu.p.duration).joint[HipCenter].z() == doctest::Approx(gu.a.hip_height()).epsilon(0.02));
  Performer cr(Action::Crouching, 5);
  CHECK(cr.at(cr.p.duration).joint[HipCenter].z() < 0.8f * cr.a.hip_height());
}

TEST_CASE("locomotion speeds are realistic") {
  struct Case {
    Action a;
    double lo, hi;  // km/h
  };
  for (Case c : {Case{Action::Walking, 3.0, 5.5}, Case{Action::Jogging, 6.0, 8.0}, Case{Action::Running, 9.0, 14.0}})
    for (uint64_t seed = 1; seed <= 8; ++seed) {
      Performer m(c.a, seed);
      const double D = m.p.duration;
      const Eigen::Vector3f d = m.at(D).joint[HipCenter] - m.at(0).joint[HipCenter];
      const double kmh = d.head<2>().norm() / D * 3.6;
      CHECK(kmh >= c.lo * 0.97);  // a slightly curved path is a bit shorter than its arc
      CHECK(kmh <= c.hi * 1.01);
    }
}

TEST_CASE("every action is continuous and humanly fast") {
  for (int ai = 0; ai < kActionCount; ++ai)
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      Performer m(Action(ai), seed * 31 + ai);
      float vmax = 0;
      const double dt = 1.0 / 120;
      BodyState prev = m.at(0);
      for (double t = dt; t <= m.p.duration; t += dt) {
        const BodyState cur = m.at(t);
        for (int j = 0; j < kJointCount; ++j) vmax = std::max(vmax, (cur.joint[j] - prev.joint[j]).norm() / float(dt));
        prev = cur;
      }
      INFO(action_label(Action(ai)), " seed ", seed);
      CHECK(vmax < 16.0f);  // the fastest human limb motions (a throw, a kick) stay below ~15 m/s
      CHECK(m.p.duration >= 1.0);
      CHECK(m.p.duration <= 7.0);
    }
}

TEST_CASE("scene timelines chain postures and stay continuous across actions") {
  ScenePlanner planner(5, 4, action_set("all"), actiond::CameraIntrinsics{});
  planner.plan_until(60);
  const Scene& sc = planner.scene();
  REQUIRE(sc.people.size() == 4);
  std::set<std::string> seen;
  for (const Person& p : sc.people) {
    CHECK(p.end() >= 60);
    for (size_t i = 0; i + 1 < p.timeline.size(); ++i) {
      const ActionParams& next = p.timeline[i + 1].params;
      const bool off_chair = next.action == Action::Falling && next.fall_from == uint8_t(FallStart::Sitting);
      CHECK(posture_after(p.timeline[i].params.action) == (off_chair ? Posture::Seated : posture_before(next.action)));
      CHECK(p.timeline[i + 1].start == doctest::Approx(p.timeline[i].end()));
    }
    float vmax = 0;
    const double dt = 1.0 / 60;
    BodyState prev = forward_kinematics(p.actor, p.pose(0));
    for (double t = dt; t < 60; t += dt) {
      const BodyState cur = forward_kinematics(p.actor, p.pose(t));
      for (int j = 0; j < kJointCount; ++j) vmax = std::max(vmax, (cur.joint[j] - prev.joint[j]).norm() / float(dt));
      prev = cur;
      seen.insert(p.action_at(t));
    }
    CHECK(vmax < 16.0f);
  }
  CHECK(seen.size() >= 8);
}
