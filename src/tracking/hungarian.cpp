#include "actiond/tracking/hungarian.hpp"

#include <algorithm>
#include <limits>

namespace actiond::tracking {

void AssignmentSolver::reserve(size_t n) {
  for (auto* v : {&u_, &v_, &minv_}) v->reserve(n + 1);
  p_.reserve(n + 1), way_.reserve(n + 1), used_.reserve(n + 1);
}

void AssignmentSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& cost, std::vector<int>& result) {
  const int rows = int(cost.rows()), cols = int(cost.cols());
  result.assign(size_t(rows), -1);
  if (rows == 0 || cols == 0) return;
  // Solved with n <= m: when there are more rows than columns, on the transpose (read in place):
  // every column then gets a row.
  const bool flip = rows > cols;
  const int n = flip ? cols : rows, m = flip ? rows : cols;
  auto at = [&](int i, int j) { return flip ? cost(j, i) : cost(i, j); };
  // Shortest augmenting paths with potentials u (rows) and v (columns), 1-based with a virtual
  // column 0; after row i is added, reduced costs a - u - v stay >= 0 and are 0 on the matching.
  const double inf = std::numeric_limits<double>::infinity();
  u_.assign(size_t(n + 1), 0.0), v_.assign(size_t(m + 1), 0.0), minv_.resize(size_t(m + 1));
  p_.assign(size_t(m + 1), 0), way_.assign(size_t(m + 1), 0), used_.resize(size_t(m + 1));
  for (int i = 1; i <= n; ++i) {
    p_[0] = i;
    int j0 = 0;
    std::fill(minv_.begin(), minv_.end(), inf);
    std::fill(used_.begin(), used_.end(), 0);
    do {
      used_[size_t(j0)] = 1;
      const int i0 = p_[size_t(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used_[size_t(j)]) continue;
        const double cur = at(i0 - 1, j - 1) - u_[size_t(i0)] - v_[size_t(j)];
        if (cur < minv_[size_t(j)]) minv_[size_t(j)] = cur, way_[size_t(j)] = j0;
        if (minv_[size_t(j)] < delta) delta = minv_[size_t(j)], j1 = j;
      }
      for (int j = 0; j <= m; ++j) {
        if (used_[size_t(j)])
          u_[size_t(p_[size_t(j)])] += delta, v_[size_t(j)] -= delta;
        else
          minv_[size_t(j)] -= delta;
      }
      j0 = j1;
    } while (p_[size_t(j0)] != 0);
    do {  // flip the augmenting path
      const int j1 = way_[size_t(j0)];
      p_[size_t(j0)] = p_[size_t(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m; ++j) {
    if (p_[size_t(j)] <= 0) continue;
    const int r = p_[size_t(j)] - 1, c = j - 1;  // row r of the solved matrix took column c
    if (flip)
      result[size_t(c)] = r;
    else
      result[size_t(r)] = c;
  }
}

std::vector<int> solve_assignment(const Eigen::MatrixXd& cost) {
  AssignmentSolver s;
  std::vector<int> out;
  s.solve(cost, out);
  return out;
}

}  // namespace actiond::tracking
