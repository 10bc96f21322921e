#include "actiond/core/error.hpp"
#include "actiond/flow/person_flow.hpp"
#include "actiond/flow/scene_flow.hpp"
#include "flow_test_clouds.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <set>
#include <vector>

using namespace actiond;
using namespace actiond::flow;
using actiond::flow::test::jittered;
using actiond::flow::test::moved;
using actiond::flow::test::textured_patch;

namespace {
FlowParams no_rejection() {
  FlowParams p;
  p.rejection.enabled = false;
  return p;
}
float median(std::vector<float> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}
// Share of defined vectors within `tol` m/s of `truth`.
double share_correct(const FlowCloud& f, const Eigen::Vector3f& truth, float tol) {
  size_t ok = 0, n = 0;
  for (size_t i = 0; i < f.size(); ++i)
    if (f.defined[i]) ++n, ok += (f.velocity(i) - truth).norm() < tol;
  return n ? double(ok) / double(n) : 0.0;
}
}  // namespace

TEST_CASE("the first cloud of a track has no flow; the second has the translation") {
  const PointCloud a = textured_patch(30, 30, 0.01f, 1);
  const Eigen::Vector3f d(0.03f, 0, 0);  // 3 grid steps: geometry alone would match in place
  const float dt = 1.f / 30;
  FlowParams p = no_rejection();
  p.match.color_weight = 0.3;  // random colours: a weight at which a colour mismatch costs > 3 cm
  PersonFlow pf(p);
  FlowStats s0 = pf.compute(a, 0.0);
  CHECK_FALSE(s0.has_previous);
  CHECK(pf.flow().defined_count() == 0);
  FlowStats s1 = pf.compute(moved(a, d), dt);
  CHECK(s1.has_previous);
  CHECK(s1.dt == doctest::Approx(dt));
  // The patch's 3 columns that move out of the old patch's area have no true partner.
  CHECK(s1.matched >= size_t(0.85 * 27 * 30));
  CHECK(share_correct(pf.flow(), d / dt, 0.01f) > 0.95);
  CHECK(pf.flow().dt == doctest::Approx(dt));
}

TEST_CASE("colour is what finds the match: geometry alone matches a shifted texture in place") {
  const PointCloud a = textured_patch(30, 30, 0.01f, 2);
  const Eigen::Vector3f d(0.02f, 0, 0.01f);
  FlowParams p = no_rejection();
  p.match.color_weight = 0.0;
  p.match.motion_prediction = "none";  // the whole patch moves: a centroid prediction would find it
  PersonFlow geometric(p);
  geometric.compute(a, 0.0);
  geometric.compute(moved(a, d), 0.1);
  CHECK(share_correct(geometric.flow(), d / 0.1f, 0.01f) < 0.2);
  for (const char* space : {"rgb", "hsv"}) {
    CAPTURE(space);
    p.match.color_weight = 0.3;
    p.match.color_space = space;
    PersonFlow coloured(p);
    coloured.compute(a, 0.0);
    coloured.compute(moved(a, d), 0.1);
    CHECK(share_correct(coloured.flow(), d / 0.1f, 0.01f) > 0.9);
  }
}

TEST_CASE("reciprocal correspondences are one-to-one and a subset of the one-way ones") {
  // A denser current cloud: one-way matching maps several current points to one previous point.
  const PointCloud prev = textured_patch(20, 20, 0.02f, 3);
  PointCloud cur = textured_patch(40, 40, 0.01f, 4);
  FlowParams p = no_rejection();
  p.match.color_weight = 0.0;
  p.match.motion_prediction = "none";
  p.match.matching = "one_way";
  PersonFlow one_way(p);
  one_way.compute(prev, 0), one_way.compute(cur, 0.1);
  p.match.matching = "reciprocal";
  PersonFlow recip(p);
  recip.compute(prev, 0), recip.compute(cur, 0.1);
  const auto& ow = one_way.correspondences();
  const auto& rc = recip.correspondences();
  CHECK(ow.size() == cur.size());
  std::set<uint32_t> prev_used;
  for (const auto& c : rc) prev_used.insert(c.prev);
  CHECK(prev_used.size() == rc.size());  // one-to-one
  CHECK(rc.size() <= prev.size());
  std::set<std::pair<uint32_t, uint32_t>> ow_pairs;
  for (const auto& c : ow) ow_pairs.insert({c.cur, c.prev});
  for (const auto& c : rc) CHECK(ow_pairs.count({c.cur, c.prev}) == 1);
  // The one-to-one rejector makes one-way correspondences one-to-one as well.
  p.match.matching = "one_way";
  p.rejection = {};
  p.rejection.min_speed = 0, p.rejection.min_support = 0;
  p.rejection.one_to_one = true;
  PersonFlow oto(p);
  oto.compute(prev, 0);
  FlowStats s = oto.compute(cur, 0.1);
  CHECK(s.matched == cur.size());
  CHECK(s.after_one_to_one == prev.size());
}

TEST_CASE("motion prediction follows a body sliding along itself by more than the point spacing") {
  // One colour, a 4 cm step on a 1 cm grid: the nearest neighbour alone matches in place.
  PointCloud a = textured_patch(30, 30, 0.01f, 20);
  for (size_t i = 0; i < a.size(); ++i) a.r[i] = a.g[i] = a.b[i] = 120;
  const Eigen::Vector3f d(0.04f, 0, 0);
  for (const char* pred : {"none", "centroid"}) {
    CAPTURE(pred);
    FlowParams p = no_rejection();
    p.match.motion_prediction = pred;
    PersonFlow pf(p);
    pf.compute(a, 0);
    pf.compute(moved(a, d), 0.1);
    const double ok = share_correct(pf.flow(), d / 0.1f, 0.01f);
    if (std::string(pred) == "none")
      CHECK(ok < 0.05);
    else
      CHECK(ok > 0.95);
  }
}

TEST_CASE("rejection: still noise falls below the norm threshold, a fast patch survives, an isolated vector does not") {
  PointCloud a = textured_patch(40, 40, 0.01f, 5);
  PointCloud b = jittered(a, 0.001f, 6);  // 1 mm sensor noise on a still surface
  // A 10 x 10 patch moves 1.5 cm (0.45 m/s at 30 Hz); one lone point far from it moves too.
  std::vector<size_t> patch, lone = {size_t(35 * 40 + 35)};
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) patch.push_back(size_t(i * 40 + j));
  for (size_t k : patch) b.z[k] += 0.015f;
  for (size_t k : lone) b.z[k] += 0.015f;
  const float dt = 1.f / 30;
  FlowParams p;
  p.match.color_weight = 0.3;
  p.rejection.min_speed = 0.1;  // 3.3 mm per frame
  p.rejection.support_radius = 0.03;
  p.rejection.min_support = 3;
  PersonFlow pf(p);
  pf.compute(a, 0);
  FlowStats s = pf.compute(b, dt);
  CHECK(s.matched > 1500);
  CHECK(s.after_speed_limit == s.after_one_to_one);  // nothing near 5 m/s
  CHECK(s.after_min_speed <= 100 + 1 + 45);          // the still noise is (nearly all) gone
  CHECK(s.after_min_speed >= 90);
  const FlowCloud& f = pf.flow();
  size_t patch_kept = 0;
  for (size_t k : patch) patch_kept += f.defined[k] && std::abs(f.vz[k] - 0.45f) < 0.05f;
  CHECK(patch_kept >= 85);
  CHECK(f.defined[lone[0]] == 0);
  CHECK(s.kept() == f.defined_count());
  CHECK(s.kept() <= 110);
  // Without rejection the still surface gets vectors of about the noise: the median of a 3-D
  // Gaussian displacement of 1 mm per axis is 1.54 mm.
  PersonFlow raw(no_rejection());
  raw.compute(a, 0);
  raw.compute(b, dt);
  std::vector<float> still;
  for (size_t i = 0; i < raw.flow().size(); ++i)
    if (raw.flow().defined[i] && i % 40 >= 12) still.push_back(raw.flow().norm[i]);
  CHECK(still.size() > 1000);
  CHECK(median(still) == doctest::Approx(0.00154f / dt).epsilon(0.25));
}

TEST_CASE("the speed limit rejects physically impossible motion") {
  const PointCloud a = textured_patch(20, 20, 0.01f, 7);
  FlowParams p;
  p.match.color_weight = 0.3;
  p.rejection.min_speed = 0, p.rejection.min_support = 0;
  p.rejection.max_speed = 5.0;
  PersonFlow pf(p);
  pf.compute(a, 0);
  FlowStats s = pf.compute(moved(a, {0.06f, 0, 0}), 0.01);  // 6 m/s
  CHECK(s.matched > 200);
  CHECK(share_correct(pf.flow(), {6.f, 0, 0}, 0.5f) == 0.0);  // every true (6 m/s) match is gone
  for (size_t i = 0; i < pf.flow().size(); ++i) CHECK(pf.flow().norm[i] <= 5.f);
  pf.compute(a, 1.0);
  s = pf.compute(moved(a, {0.04f, 0, 0}), 1.01);  // 4 m/s
  CHECK(s.after_speed_limit == s.matched);
}

TEST_CASE("change detection queries only the points in newly occupied voxels") {
  PointCloud a = textured_patch(40, 40, 0.01f, 8);
  PointCloud b = a;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) b.y[size_t(i * 40 + j)] -= 0.05f;  // a 10 x 10 patch steps 5 cm forward
  FlowParams p = no_rejection();
  p.match.color_weight = 0.3;
  p.change.enabled = true;
  p.change.voxel_size = 0.02;
  PersonFlow pf(p);
  pf.compute(a, 0);
  FlowStats s = pf.compute(b, 0.1);
  CHECK(s.queried == 100);
  CHECK(s.matched >= 90);
  CHECK(share_correct(pf.flow(), {0, -0.5f, 0}, 0.01f) > 0.95);
}

TEST_CASE("the previous velocity is the matched point's velocity one frame earlier") {
  const PointCloud a = textured_patch(30, 30, 0.01f, 9);
  FlowParams p = no_rejection();
  p.match.color_weight = 0.3;
  PersonFlow pf(p);
  pf.compute(a, 0);
  pf.compute(moved(a, {0.01f, 0, 0}), 0.1);  // 0.1 m/s in x
  pf.compute(moved(a, {0.01f, 0, 0.02f}), 0.2);  // then 0.2 m/s in z
  const FlowCloud& f = pf.flow();
  size_t ok = 0, n = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    if (!f.defined[i]) continue;
    ++n;
    ok += std::abs(f.vz[i] - 0.2f) < 1e-3f && std::abs(f.pvx[i] - 0.1f) < 1e-3f && std::abs(f.pvz[i]) < 1e-3f;
  }
  CHECK(n > 700);
  CHECK(double(ok) / double(n) > 0.95);
  CHECK((f.final_point(0) - (f.points.point(0) + 0.1f * f.velocity(0))).norm() < 1e-6f);
}

TEST_CASE("reference = median removes the person's bulk motion from the arm's flow") {
  PointCloud body = textured_patch(30, 30, 0.01f, 10);
  const Eigen::Vector3f walk(0.03f, 0, 0), arm_extra(0, 0, 0.02f);  // per 0.1 s frame
  PointCloud next = moved(body, walk);
  for (int i = 0; i < 6; ++i)
    for (int j = 24; j < 30; ++j) next.z[size_t(i * 30 + j)] += arm_extra.z();
  for (const char* ref : {"absolute", "median"}) {
    CAPTURE(ref);
    FlowParams p = no_rejection();
    p.match.color_weight = 0.3;
    p.reference = ref;
    PersonFlow pf(p);
    pf.compute(body, 0);
    FlowStats s = pf.compute(next, 0.1);
    const FlowCloud& f = pf.flow();
    const bool rel = std::string(ref) == "median";
    const Eigen::Vector3f body_v = rel ? Eigen::Vector3f::Zero() : Eigen::Vector3f(walk / 0.1f);
    const Eigen::Vector3f arm_v = body_v + arm_extra / 0.1f;
    CHECK(Eigen::Vector3f(s.reference_velocity[0], s.reference_velocity[1], s.reference_velocity[2]).isApprox(
        rel ? Eigen::Vector3f(walk / 0.1f) : Eigen::Vector3f::Zero(), 1e-3f));
    size_t arm_ok = 0, body_ok = 0;
    for (size_t i = 0; i < f.size(); ++i) {
      if (!f.defined[i]) continue;
      const bool arm = i / 30 < 6 && i % 30 >= 24;
      (arm ? arm_ok : body_ok) += (f.velocity(i) - (arm ? arm_v : body_v)).norm() < 0.01f;
    }
    CHECK(arm_ok >= 25);
    CHECK(body_ok >= 700);
  }
}

TEST_CASE("a gap in time restarts the flow") {
  const PointCloud a = textured_patch(10, 10, 0.01f, 11);
  FlowParams p;
  p.max_dt = 0.5;
  PersonFlow pf(p);
  pf.compute(a, 0);
  CHECK_FALSE(pf.compute(a, 0.8).has_previous);
  CHECK(pf.compute(a, 0.9).has_previous);
  CHECK_FALSE(pf.compute(a, 0.9).has_previous);  // dt = 0
  CHECK(pf.flow().defined_count() == 0);
}

TEST_CASE("the grid and the k-d tree search give the same flow") {
  PointCloud a = jittered(textured_patch(40, 40, 0.015f, 30), 0.003f, 31);
  PointCloud b = jittered(moved(a, {0.02f, 0, 0.01f}), 0.003f, 32);
  a.z[3] = std::nanf("");
  for (const char* matching : {"reciprocal", "one_way"}) {
    CAPTURE(matching);
    FlowParams p;
    p.match.matching = matching;
    p.match.search = "grid";
    PersonFlow grid(p);
    p.match.search = "kdtree";
    PersonFlow tree(p);
    grid.compute(a, 0), tree.compute(a, 0);
    const FlowStats sg = grid.compute(b, 0.1), st = tree.compute(b, 0.1);
    CHECK(sg.matched == st.matched);
    CHECK(sg.kept() == st.kept());
    REQUIRE(grid.correspondences().size() == tree.correspondences().size());
    for (size_t k = 0; k < grid.correspondences().size(); ++k) {
      CHECK(grid.correspondences()[k].cur == tree.correspondences()[k].cur);
      CHECK(grid.correspondences()[k].prev == tree.correspondences()[k].prev);
    }
  }
}

TEST_CASE("empty and NaN-holding clouds give no vectors and no crash") {
  PersonFlow pf;
  PointCloud empty;
  pf.compute(empty, 0);
  CHECK(pf.compute(empty, 0.1).matched == 0);
  PointCloud a = textured_patch(10, 10, 0.01f, 12);
  a.z[5] = std::nanf("");
  pf.compute(a, 0.2);
  FlowStats s = pf.compute(a, 0.3);
  CHECK(s.points == 100);
  CHECK(pf.flow().defined[5] == 0);
}

TEST_CASE("unknown option values are InputErrors naming the field") {
  FlowParams p;
  p.match.matching = "both";
  CHECK_THROWS_WITH_AS(PersonFlow{p}, doctest::Contains("flow.match.matching"), InputError);
  p = {};
  p.match.color_space = "lab";
  CHECK_THROWS_WITH_AS(SceneFlow{p}, doctest::Contains("flow.match.color_space"), InputError);
  p = {};
  p.match.motion_prediction = "icp";
  CHECK_THROWS_WITH_AS(PersonFlow{p}, doctest::Contains("flow.match.motion_prediction"), InputError);
  p = {};
  p.match.search = "octree";
  CHECK_THROWS_WITH_AS(PersonFlow{p}, doctest::Contains("flow.match.search"), InputError);
  p = {};
  p.match.grid_cell = 0;
  CHECK_THROWS_WITH_AS(PersonFlow{p}, doctest::Contains("flow.match.grid_cell"), InputError);
  p = {};
  p.reference = "torso";
  CHECK_THROWS_WITH_AS(PersonFlow{p}, doctest::Contains("flow.reference"), InputError);
}

TEST_CASE("SceneFlow keeps one flow per track and forgets tracks not seen for a while") {
  FlowParams p = no_rejection();
  p.match.color_weight = 0.3;
  p.forget_after = 1.0;
  SceneFlow sf(p);
  const PointCloud a = textured_patch(10, 10, 0.01f, 13), b = textured_patch(10, 10, 0.01f, 14, {1, 3, 0});
  sf.compute(1, a, 0.0);
  sf.compute(2, b, 0.0);
  CHECK_FALSE(sf.compute(3, a, 0.1).has_previous);
  FlowStats s = sf.compute(1, moved(a, {0.01f, 0, 0}), 0.1);
  CHECK(s.has_previous);
  CHECK(sf.flow(1)->defined_count() > 80);
  CHECK(sf.tracks() == 3);
  sf.forget_stale(1.05);  // 2 last seen at 0.0
  CHECK(sf.tracks() == 2);
  CHECK(sf.flow(2) == nullptr);
  CHECK_FALSE(sf.compute(2, b, 1.1).has_previous);  // a new track reusing the storage starts fresh
}
