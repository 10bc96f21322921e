#pragma once
// Optimal assignment (Hungarian / Munkres algorithm, in the O(n^2 m) shortest augmenting path
// form with row and column potentials): the global nearest neighbour association of the tracker.
#include <Eigen/Core>

#include <vector>

namespace actiond::tracking {

// Minimises the sum of cost(r, assignment[r]) over a rectangular matrix: every row gets a
// distinct column when rows <= cols, otherwise every column gets a distinct row and the other
// rows get -1. Costs must be finite (use a large value for forbidden pairs and drop them after).
// The solver keeps its work arrays, so a steady tracker allocates nothing per frame.
class AssignmentSolver {
 public:
  void solve(const Eigen::Ref<const Eigen::MatrixXd>& cost, std::vector<int>& assignment);
  // Room for problems of up to n rows and columns without allocation.
  void reserve(size_t n);

 private:
  std::vector<double> u_, v_, minv_;
  std::vector<int> p_, way_;
  std::vector<char> used_;
};

// The same, allocating its result and work arrays.
std::vector<int> solve_assignment(const Eigen::MatrixXd& cost);

}  // namespace actiond::tracking
