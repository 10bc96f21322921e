#pragma once
// Optimal assignment (Hungarian / Munkres algorithm, in the O(n^2 m) shortest augmenting path
// form with row and column potentials): the global nearest neighbour association of the tracker.
#include <Eigen/Core>

#include <vector>

namespace actiond::tracking {

// Minimises the sum of cost(r, assignment[r]) over a rectangular matrix: every row gets a
// distinct column when rows <= cols, otherwise every column gets a distinct row and the other
// rows get -1. Costs must be finite (use a large value for forbidden pairs and drop them after).
std::vector<int> solve_assignment(const Eigen::MatrixXd& cost);

}  // namespace actiond::tracking
