#include "actiond/recognition/global_cues.hpp"

#include "test_support.hpp"

using namespace actiond::recognition;

namespace {
// Feeds a track at `fps` for `seconds` with a centroid moving at velocity v and box height h(t).
std::string run(double fps, double seconds, Eigen::Vector3f v, float h0 = 1.75f, float dh = 0.f,
                GlobalCuesParams p = {}) {
  GlobalCues g(p);
  std::string label;
  for (int i = 0; i <= int(seconds * fps); ++i) {
    double t = i / fps;
    Eigen::Vector3f c = Eigen::Vector3f(0, 0, 0.9f) + v * float(t);
    float h = h0 + dh * float(t);
    label = g.update(t, c, Eigen::Vector3f(0.5f, 0.3f, h));
  }
  return label;
}
}  // namespace

TEST_CASE("centroid speed rules of thesis 4.2, independent of the frame rate") {
  for (double fps : {8.0, 15.0, 30.0, 60.0}) {
    CAPTURE(fps);
    CHECK(run(fps, 2, {0.01f, 0, 0}) == "standing");            // 0.036 km/h
    CHECK(run(fps, 2, {1.0f, 0.3f, 0}) == "walking");           // 3.8 km/h
    CHECK(run(fps, 2, {0, 1.9f, 0}) == "jogging");              // 6.8 km/h
    CHECK(run(fps, 2, {2.6f, 0, 0}) == "running");              // 9.4 km/h
    CHECK(run(fps, 1, {0, 0, -0.4f}) == "crouching");           // centroid lowering
    CHECK(run(fps, 1, {0, 0, 0.4f}) == "standing_up");          // rising
  }
  // Backward search in frames gives the same at a fixed rate.
  GlobalCuesParams frames;
  frames.velocity_search = VelocitySearch::frames;
  frames.back_frames = 5;
  CHECK(run(30, 2, {1.0f, 0, 0}, 1.75f, 0, frames) == "walking");
}

TEST_CASE("a seated box is sitting, lowering into it is crouching first") {
  GlobalCuesParams p;
  GlobalCues g(p);
  const double fps = 30;
  std::vector<std::string> labels;
  for (int i = 0; i <= 120; ++i) {
    double t = i / fps;
    // 1 s standing, 1 s lowering by 0.4 m (height 1.75 -> 1.25), then 2 s seated.
    float drop = float(std::clamp(t - 1.0, 0.0, 1.0)) * 0.4f;
    Eigen::Vector3f c(0, 0, 0.9f - drop);
    labels.push_back(g.update(t, c, Eigen::Vector3f(0.5f, 0.6f, 1.75f - 1.25f * drop)));
  }
  CHECK(labels[25] == "standing");
  CHECK(labels[48] == "crouching");
  CHECK(labels.back() == "sitting");
}

TEST_CASE("hysteresis: a speed that dithers around a threshold does not flicker") {
  GlobalCuesParams p;
  GlobalCues g(p);
  const double fps = 30;
  int changes = 0;
  std::string last;
  double x = 0;
  for (int i = 0; i <= 300; ++i) {
    double t = i / fps;
    // 6 km/h +- 0.5 km/h, alternating every 5 frames (0.17 s < hold_s).
    double kmh = (i / 5) % 2 ? 6.5 : 5.5;
    x += kmh / 3.6 / fps;
    const std::string& l = g.update(t, Eigen::Vector3f(float(x), 0, 0.9f), Eigen::Vector3f(0.5f, 0.3f, 1.75f));
    if (!l.empty() && l != last) ++changes, last = l;
  }
  CHECK(changes <= 2);
  GlobalCuesParams none = p;
  none.hold_s = 0;
  GlobalCues raw(none);
  x = 0;
  changes = 0;
  last.clear();
  for (int i = 0; i <= 300; ++i) {
    double kmh = (i / 15) % 2 ? 7.5 : 4.5;  // slower dither: without hysteresis it follows
    x += kmh / 3.6 / fps;
    const std::string& l = raw.update(i / fps, Eigen::Vector3f(float(x), 0, 0.9f), Eigen::Vector3f(0.5f, 0.3f, 1.75f));
    if (!l.empty() && l != last) ++changes, last = l;
  }
  CHECK(changes >= 10);
}

TEST_CASE("no label until the backward search reaches far enough") {
  GlobalCues g({});
  CHECK(g.update(0.0, {0, 0, 1}, {0.5f, 0.3f, 1.7f}).empty());
  CHECK(g.update(0.2, {0, 0, 1}, {0.5f, 0.3f, 1.7f}).empty());
  CHECK_FALSE(g.has_velocity());
  CHECK(g.update(0.6, {0, 0, 1}, {0.5f, 0.3f, 1.7f}) == "standing");
}
