// The person_down rule: lying on the floor for person_down_s raises one alert, at that time;
// a sofa, a crouch or a moment down do not; getting up (or the track ending) ends it.
#include "actiond/recognition/person_down.hpp"

#include <doctest/doctest.h>

#include <vector>

using actiond::recognition::PersonDown;
using actiond::recognition::PersonDownEvent;
using actiond::recognition::PersonDownParams;

namespace {

// A person standing until t_down, then with the given box until t_up, then standing; fps frames a second.
std::vector<PersonDownEvent> run(double fps, double t_down, double t_up, float top, float bottom, double end = 20) {
  PersonDown rule{PersonDownParams{}};
  std::vector<PersonDownEvent> out;
  for (int i = 0; i / fps < end; ++i) {
    const double t = i / fps;
    const bool down = t >= t_down && t < t_up;
    rule.update(t, 7, down ? top : 1.75f, down ? bottom : 0.02f, out);
  }
  return out;
}

}  // namespace

TEST_CASE("lying on the floor for person_down_s raises person_down once, person_up when up again") {
  for (double fps : {15.0, 30.0}) {
    INFO("fps ", fps);
    const auto ev = run(fps, 2.0, 12.0, 0.35f, 0.05f);
    REQUIRE(ev.size() == 2);
    CHECK(ev[0].down);
    CHECK(ev[0].track == 7);
    CHECK(ev[0].since == doctest::Approx(2.0).epsilon(1.0 / fps));
    CHECK(ev[0].t == doctest::Approx(5.0).epsilon(1.5 / fps));  // 3 s (the default) later
    CHECK(ev[0].confidence == doctest::Approx(1.0));
    CHECK_FALSE(ev[1].down);
    CHECK(ev[1].since == doctest::Approx(ev[0].since));
    CHECK(ev[1].t == doctest::Approx(12.0).epsilon(1.0 / fps));  // when first seen up, reported 1 s later
  }
}

TEST_CASE("a sofa, a crouch and a short time down raise nothing") {
  CHECK(run(30, 2.0, 15.0, 0.85f, 0.45f).empty());  // lying on a sofa: the body's bottom at seat height
  CHECK(run(30, 2.0, 15.0, 1.0f, 0.02f).empty());   // crouching: the head stays near 1 m
  CHECK(run(30, 2.0, 4.5, 0.35f, 0.05f).empty());   // down 2.5 s, up again
}

TEST_CASE("a moment seen up does not restart the count; unseen frames neither count nor reset") {
  PersonDown rule{PersonDownParams{}};
  std::vector<PersonDownEvent> out;
  for (int i = 0; i < 30 * 10; ++i) {
    const double t = i / 30.0;
    if (t > 2.5 && t < 3.5) continue;        // not seen for a second
    const bool blip = t > 3.8 && t < 4.0;    // an arm up for 0.2 s
    rule.update(t, 3, blip ? 0.9f : 0.3f, 0.05f, out);
  }
  REQUIRE(out.size() == 1);
  CHECK(out[0].since == doctest::Approx(0.0));
  CHECK(out[0].t == doctest::Approx(3.5).epsilon(0.05));  // the first frame seen after 3 s
  CHECK(rule.is_down(3));
  rule.forget(10.0, 3, out);  // the track ends while down: the alert ends with it
  REQUIRE(out.size() == 2);
  CHECK_FALSE(out[1].down);
  CHECK(out[1].t == doctest::Approx(10.0));
  CHECK_FALSE(rule.is_down(3));
}

TEST_CASE("person_down_s sets the time") {
  PersonDownParams p;
  p.seconds = 6.0;
  PersonDown rule{p};
  std::vector<PersonDownEvent> out;
  for (int i = 0; i < 30 * 10; ++i) rule.update(i / 30.0, 1, 0.3f, 0.05f, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0].t == doctest::Approx(6.0).epsilon(0.02));
}
