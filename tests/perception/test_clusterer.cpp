#include "actiond/perception/clusterer.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <vector>

using namespace actiond;
using namespace actiond::perception;

namespace {
// Reference: connected components of "within tolerance" by brute force, as sorted member lists.
std::vector<std::vector<uint32_t>> brute_force(const PointCloud& pts, const ClusterParams& cp, float tol) {
  std::vector<uint32_t> kept;
  for (uint32_t i = 0; i < pts.size(); ++i)
    if (pts.z[i] > cp.min_height && pts.z[i] <= cp.max_height) kept.push_back(i);
  std::vector<int> label(pts.size(), -1);
  std::vector<std::vector<uint32_t>> out;
  for (uint32_t seed : kept) {
    if (label[seed] >= 0) continue;
    std::vector<uint32_t> comp{seed}, stack{seed};
    label[seed] = int(out.size());
    while (!stack.empty()) {
      const uint32_t a = stack.back();
      stack.pop_back();
      for (uint32_t b : kept)
        if (label[b] < 0 && (pts.point(a) - pts.point(b)).norm() <= tol)
          label[b] = int(out.size()), comp.push_back(b), stack.push_back(b);
    }
    std::sort(comp.begin(), comp.end());
    out.push_back(comp);
  }
  std::erase_if(out, [&](const auto& c) { return c.size() < size_t(cp.min_points) || c.size() > size_t(cp.max_points); });
  return out;
}
}  // namespace

TEST_CASE("Clusterer equals brute-force connected components (random blobs, order of first point)") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  ClusterParams cp;
  cp.min_points = 3;
  cp.max_points = 400;
  for (int round = 0; round < 20; ++round) {
    PointCloud pts;
    const int blobs = 2 + round % 5;
    for (int b = 0; b < blobs; ++b) {
      const Eigen::Vector3f c(2 * u(rng), 2 * u(rng), 1.2f + u(rng));
      const float spread = 0.05f + 0.1f * float(round % 3);
      for (int i = 0; i < 60; ++i)
        pts.push_back(c.x() + spread * u(rng), c.y() + spread * u(rng), c.z() + spread * u(rng), 1, 2, 3);
    }
    for (int i = 0; i < 30; ++i) pts.push_back(2 * u(rng), 2 * u(rng), 1.5f + 2 * u(rng), 1, 2, 3);  // scatter
    Clusterer cl(cp, 0.06);
    const Clusters& got = cl.cluster(pts);
    const auto want = brute_force(pts, cp, 0.12f);
    REQUIRE(got.size() == want.size());
    for (size_t c = 0; c < got.size(); ++c) {
      std::vector<uint32_t> g(got[c].begin(), got[c].end());
      CHECK(std::is_sorted(g.begin(), g.end()));  // members in the order of the points
      CHECK(g == want[c]);                        // and clusters in the order of their first point
    }
  }
}

TEST_CASE("Clusterer: height limits, and a cloud too wide for a fine dense grid") {
  ClusterParams cp;
  cp.min_points = 2;
  PointCloud pts;
  for (int i = 0; i < 5; ++i) pts.push_back(i * 0.1f, 0, 1.0f, 1, 1, 1);          // a person's height
  for (int i = 0; i < 5; ++i) pts.push_back(i * 0.1f, 1.0f, 3.2f, 1, 1, 1);       // above max_height (3 m)
  for (int i = 0; i < 5; ++i) pts.push_back(5000.0f + i * 0.1f, 0, 1.0f, 1, 1, 1);  // 5 km away
  for (int i = 0; i < 2; ++i) pts.push_back(-4000.0f, i * 0.2f, 1.0f, 1, 1, 1);   // 0.2 m apart: apart
  Clusterer cl(cp, 0.06);
  const Clusters& c = cl.cluster(pts);
  REQUIRE(c.size() == 2);
  CHECK(c[0].size() == 5);
  CHECK(c[0][0] == 0);
  CHECK(c[1].size() == 5);
  CHECK(c[1][0] == 10);
  cp.max_height = 4.0;
  Clusterer high(cp, 0.06);
  CHECK(high.cluster(pts).size() == 3);
  CHECK(high.cluster(PointCloud{}).size() == 0);
}
