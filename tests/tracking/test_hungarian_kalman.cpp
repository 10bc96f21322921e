#include "actiond/tracking/constant_velocity_filter.hpp"
#include "actiond/tracking/hungarian.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <numeric>
#include <random>

using namespace actiond::tracking;

namespace {
double total(const Eigen::MatrixXd& c, const std::vector<int>& a) {
  double s = 0;
  for (int r = 0; r < int(a.size()); ++r)
    if (a[r] >= 0) s += c(r, a[r]);
  return s;
}
// Minimum over all injective maps of the smaller side into the larger.
double brute_force(const Eigen::MatrixXd& c) {
  const bool t = c.rows() > c.cols();
  const Eigen::MatrixXd m = t ? Eigen::MatrixXd(c.transpose()) : c;
  std::vector<int> cols(m.cols());
  std::iota(cols.begin(), cols.end(), 0);
  double best = 1e300;
  do {
    double s = 0;
    for (int r = 0; r < m.rows(); ++r) s += m(r, cols[r]);
    best = std::min(best, s);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}
}  // namespace

TEST_CASE("Hungarian: optimal assignment on known matrices") {
  Eigen::MatrixXd c(3, 3);
  c << 4, 1, 3, 2, 0, 5, 3, 2, 2;
  const auto a = solve_assignment(c);
  CHECK(a == std::vector<int>{1, 0, 2});
  CHECK(total(c, a) == 5);
  // Greedy (row by row, cheapest free column) would give 1 + 2 + 2... here a trap for greedy:
  Eigen::MatrixXd g(2, 2);
  g << 1, 2, 2, 100;
  CHECK(solve_assignment(g) == std::vector<int>{1, 0});
  Eigen::MatrixXd rect(2, 4);  // more columns than rows
  rect << 9, 9, 1, 9, 9, 9, 2, 3;
  CHECK(solve_assignment(rect) == std::vector<int>{2, 3});
  Eigen::MatrixXd tall(3, 1);  // more rows than columns: one row gets the column
  tall << 5, 1, 3;
  CHECK(solve_assignment(tall) == std::vector<int>{-1, 0, -1});
  CHECK(solve_assignment(Eigen::MatrixXd(0, 3)).empty());
  CHECK(solve_assignment(Eigen::MatrixXd(2, 0)) == std::vector<int>{-1, -1});
}

TEST_CASE("Hungarian matches brute force on random small matrices") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 10);
  std::uniform_int_distribution<int> dim(1, 6);
  AssignmentSolver reused;
  std::vector<int> again;
  for (int trial = 0; trial < 300; ++trial) {
    const int r = dim(rng), k = dim(rng);
    Eigen::MatrixXd c(r, k);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < k; ++j) c(i, j) = trial % 3 == 0 ? std::floor(u(rng)) : u(rng);  // ties too
    const auto a = solve_assignment(c);
    // One solver reused across shapes (as the tracker does) gives the same answer.
    reused.solve(c, again);
    CHECK(again == a);
    // A valid matching of min(r, k) pairs with distinct columns.
    std::vector<int> used;
    for (int x : a)
      if (x >= 0) used.push_back(x);
    CHECK(int(used.size()) == std::min(r, k));
    std::sort(used.begin(), used.end());
    CHECK(std::adjacent_find(used.begin(), used.end()) == used.end());
    CHECK(total(c, a) == doctest::Approx(brute_force(c)).epsilon(1e-9));
  }
}

TEST_CASE("Constant-velocity Kalman filter: velocity converges, gating grows with the gap") {
  ConstantVelocityFilter f;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.05);
  const Eigen::Vector2d v(1.2, -0.4), p0(0.5, 3.0);
  f.init(p0, 1.7);
  const double dt = 1.0 / 30;
  for (int i = 1; i <= 90; ++i) {
    f.predict(dt);
    f.update(p0 + v * (i * dt) + Eigen::Vector2d(noise(rng), noise(rng)), 1.7 + noise(rng) * 0.2);
  }
  CHECK((f.velocity() - v).norm() < 0.15);
  CHECK((f.position() - (p0 + v * 3.0)).norm() < 0.06);
  CHECK(std::abs(f.height() - 1.7) < 0.03);
  // A measurement 0.5 m off is far outside the gate right after an update, inside after 1 s
  // of prediction without measurements.
  const Eigen::Vector2d off = f.position() + Eigen::Vector2d(0.5, 0);
  CHECK(f.mahalanobis2(off) > 13.8);
  for (int i = 0; i < 30; ++i) f.predict(dt);
  CHECK(f.mahalanobis2(f.position() + Eigen::Vector2d(0.5, 0)) < 13.8);
  CHECK((f.position() - (p0 + v * 4.0)).norm() < 0.2);  // coasted along the velocity
}
