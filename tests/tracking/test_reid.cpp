// Identity through occlusion, crossing, leaving and coming back (ReidParams), on synthetic
// detections whose points carry the colours of a shirt and of trousers.
#include "actiond/tracking/tracker.hpp"

#include <doctest/doctest.h>

#include <array>

using namespace actiond;
using namespace actiond::perception;
using namespace actiond::tracking;

namespace {
using Rgb = std::array<uint8_t, 3>;
struct Look {
  Rgb shirt, trousers;
};
constexpr Rgb kRed{200, 30, 30}, kBlue{30, 60, 200}, kGreen{40, 150, 60}, kGrey{90, 90, 95}, kSkin{224, 172, 105};

// A standing person at (x, y): a column of points, shoes up to 0.15 of the height, trousers up
// to half, the shirt up to 0.85 (as many points as the trousers), the head above; the
// whole-body histogram from the same points.
Detection person(float x, float y, float h, const Look& look) {
  Detection d;
  d.centroid = {x, y, h * 0.55f};
  d.box = Eigen::AlignedBox3f(Eigen::Vector3f(x - 0.2f, y - 0.15f, 0), Eigen::Vector3f(x + 0.2f, y + 0.15f, h));
  d.height = h;
  d.confidence = 1;
  for (int k = 0; k < 40; ++k) {
    const float z = h * (float(k) + 0.5f) / 40;
    const Rgb& c = z < 0.15f * h ? kGrey : z < 0.5f * h ? look.trousers : z < 0.85f * h ? look.shirt : kSkin;
    d.cloud.push_back(x, y, z, c[0], c[1], c[2]);
    d.histogram.add(c[0], c[1], c[2]);
  }
  d.histogram.normalise();
  return d;
}

struct Run {
  Tracker tracker;
  double t = 0;
  explicit Run(const TrackingParams& p = {}) : tracker(p) {}
  const std::vector<Track>& step(const std::vector<Detection>& d) { return tracker.update(d, t += 1.0 / 30); }
  // The id of the confirmed track on detection j of the last step (0 = none).
  uint64_t id(size_t j) const {
    const int k = tracker.track_of_detection(j);
    if (k < 0 || tracker.tracks()[size_t(k)].state != TrackState::Confirmed) return 0;
    return tracker.tracks()[size_t(k)].id;
  }
};
}  // namespace

TEST_CASE("Appearance: upper and lower body tell apart what one histogram of the whole person cannot") {
  const Detection a = person(0, 3, 1.8f, {kRed, kBlue}), b = person(0, 3, 1.8f, {kBlue, kRed});
  CHECK(histogram_distance(a.histogram, b.histogram) < 0.01f);  // the same colours, in other places
  Appearance pa, pb, pa2;
  describe_appearance(a.cloud, a.height, pa);
  describe_appearance(b.cloud, b.height, pb);
  describe_appearance(person(1, 2, 1.8f, {kRed, kBlue}).cloud, 1.8f, pa2);
  CHECK(appearance_distance(pa, pb) > 0.6f);
  CHECK(appearance_distance(pa, pa2) < 0.01f);
  CHECK(pa.height == doctest::Approx(1.8f));
  // Legs hidden (behind a table): the shirt alone is compared.
  Appearance shirt_only = pa;
  shirt_only.lower.clear();
  CHECK(appearance_distance(shirt_only, pa2) < 0.01f);
  CHECK(appearance_distance(shirt_only, pb) > 0.6f);
}

TEST_CASE("Tracker: a person occluded for N frames keeps the id") {
  // Walks along x at 0.6 m/s next to a standing person, hidden for N frames; reappears where the
  // walk has taken them (up to 1.8 m further: beyond the second round's reach after 2 s).
  for (int n : {10, 45, 90}) {
    CAPTURE(n);
    for (double timeout : {120.0, 0.0}) {
      CAPTURE(timeout);
      TrackingParams p;
      p.reid.timeout = timeout;
      Run r(p);
      const Look walker{kRed, kGrey}, other{kGreen, kBlue};
      float x = -1.5f;
      uint64_t id = 0, other_id = 0;
      for (int i = 0; i < 20; ++i, x += 0.02f) r.step({person(x, 3, 1.8f, walker), person(0, 4.5f, 1.7f, other)});
      id = r.id(0), other_id = r.id(1);
      REQUIRE(id != 0);
      REQUIRE(other_id != 0);
      for (int i = 0; i < n; ++i, x += 0.02f) r.step({person(0, 4.5f, 1.7f, other)});
      for (int i = 0; i < 5; ++i, x += 0.02f) r.step({person(x, 3, 1.8f, walker), person(0, 4.5f, 1.7f, other)});
      CHECK(r.id(1) == other_id);
      // Beyond lost_timeout (2 s) only re-identification brings the id back.
      if (timeout > 0 || n < 60)
        CHECK(r.id(0) == id);
      else
        CHECK(r.id(0) != id);
    }
  }
}

TEST_CASE("Tracker: two people crossing, detected as one for a moment, keep their ids") {
  // The same colours in swapped places (red over blue, blue over red): one histogram of the
  // whole person is the same for both, so motion and the upper/lower split must decide.
  Run r;
  const Look a{kRed, kBlue}, b{kBlue, kRed};
  uint64_t id_a = 0, id_b = 0;
  int switches = 0;
  for (int i = 0; i <= 150; ++i) {
    const float s = float(i) / 30;
    const float xa = -1.5f + 0.6f * s, xb = 1.5f - 0.6f * s;  // they meet at 2.5 s
    std::vector<Detection> d;
    if (std::abs(xa - xb) < 0.35f) {
      // One detection of the two, between them, with both people's points.
      Detection m = person(0.5f * (xa + xb), 3.1f, 1.8f, a);
      const Detection other = person(0.5f * (xa + xb), 3.1f, 1.8f, b);
      for (size_t k = 0; k < other.cloud.size(); ++k)
        m.cloud.push_back(other.cloud.x[k], other.cloud.y[k], other.cloud.z[k], other.cloud.r[k], other.cloud.g[k],
                          other.cloud.b[k]);
      m.box = Eigen::AlignedBox3f(Eigen::Vector3f(std::min(xa, xb) - 0.2f, 2.85f, 0),
                                  Eigen::Vector3f(std::max(xa, xb) + 0.2f, 3.35f, 1.8f));
      d.push_back(m);
    } else {
      d = {person(xa, 3.0f, 1.8f, a), person(xb, 3.2f, 1.8f, b)};
    }
    r.step(d);
    if (i == 10) id_a = r.id(0), id_b = r.id(1);
    if (i > 10 && d.size() == 2) {
      switches += r.id(0) != id_a;
      switches += r.id(1) != id_b;
    }
  }
  REQUIRE(id_a != 0);
  REQUIRE(id_b != 0);
  CHECK(id_a != id_b);
  CHECK(switches == 0);
}

TEST_CASE("Tracker: a person leaving and coming back within reid.timeout keeps the id, after it a new one") {
  for (double away : {20.0, 40.0}) {
    CAPTURE(away);
    TrackingParams p;
    p.reid.timeout = 30;
    Run r(p);
    const Look look{kGreen, kGrey};
    for (int i = 0; i < 30; ++i) r.step({person(2.0f + 0.02f * float(i), 3, 1.75f, look)});  // walks out at x 2.6
    const uint64_t id = r.id(0);
    REQUIRE(id != 0);
    for (int i = 0; i < int(away * 30); ++i) r.step({});
    CHECK(r.tracker.tracks().empty());  // deleted after lost_timeout: reported lost
    bool returned = false;
    for (int i = 0; i < 10; ++i) {
      const auto& ts = r.step({person(2.5f - 0.02f * float(i), 3.3f, 1.76f, look)});  // back in, elsewhere
      for (const Track& k : ts) returned |= k.returned;
    }
    if (away < p.reid.timeout) {
      CHECK(r.id(0) == id);
      CHECK(returned);  // the pipeline does not count a returning person twice
    } else {
      CHECK(r.id(0) != id);
      CHECK(r.id(0) != 0);
      CHECK_FALSE(returned);
    }
  }
}

TEST_CASE("Tracker: appearance decides between two departed candidates") {
  // Two people of one height, red over blue and blue over red, leave through the same spot; they
  // come back one after the other, in either order, and each gets their own id.
  for (bool a_first : {true, false}) {
    CAPTURE(a_first);
    Run r;
    const Look a{kRed, kBlue}, b{kBlue, kRed};
    for (int i = 0; i < 30; ++i) r.step({person(2.0f, 3.0f, 1.8f, a), person(2.0f, 3.6f, 1.8f, b)});
    const uint64_t id_a = r.id(0), id_b = r.id(1);
    REQUIRE(id_a != 0);
    REQUIRE(id_b != 0);
    for (int i = 0; i < 150; ++i) r.step({});  // 5 s away: both deleted
    REQUIRE(r.tracker.tracks().empty());
    CHECK(r.tracker.departed() == 2);
    const Look& first = a_first ? a : b;
    const Look& second = a_first ? b : a;
    for (int i = 0; i < 10; ++i) r.step({person(2.0f, 3.3f, 1.8f, first)});
    CHECK(r.id(0) == (a_first ? id_a : id_b));
    for (int i = 0; i < 10; ++i) r.step({person(2.0f, 3.3f, 1.8f, first), person(0.5f, 3.3f, 1.8f, second)});
    CHECK(r.id(0) == (a_first ? id_a : id_b));
    CHECK(r.id(1) == (a_first ? id_b : id_a));
    CHECK(r.tracker.departed() == 0);
  }
}
