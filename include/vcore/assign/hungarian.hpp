#pragma once
/// @file hungarian.hpp
/// Linear assignment by the Hungarian (Kuhn-Munkres) algorithm with row and
/// column potentials and shortest augmenting paths, O(n^2 m) for an n x m
/// cost matrix (n <= m), i.e. O(N^3) for a square one. Used by ALAS
/// (paper section III-C, eq. 12) and usable on its own.
#include <vector>

#include <Eigen/Core>

namespace vcore::assign {

/// Row -> column assignment minimizing the summed cost.
///
/// Rectangular matrices are accepted: with rows <= cols every row gets a
/// distinct column; with rows > cols every column gets a distinct row and
/// the rows left over get -1.
/// @param cost rows x cols, every entry finite (an empty matrix gives {}).
/// @returns assignment[r] = column of row r, or -1.
/// @throws InvalidArgument when an entry is not finite.
std::vector<int> solve_assignment(const Eigen::MatrixXd& cost);

/// Summed cost of an assignment (entries -1 are skipped).
double assignment_cost(const Eigen::MatrixXd& cost, const std::vector<int>& assignment);

/// Reusable solver: keeps its work buffers, so repeated solves of the same
/// size allocate nothing.
class HungarianSolver {
 public:
  /// Same contract as solve_assignment(); the returned reference stays valid
  /// until the next call.
  const std::vector<int>& solve(const Eigen::MatrixXd& cost);

 private:
  void solve_rows_le_cols(const Eigen::MatrixXd& c, bool transposed);
  std::vector<double> a_, u_, v_, min_to_;
  std::vector<int> match_col_, way_;
  std::vector<char> used_;
  std::vector<int> result_;
};

}  // namespace vcore::assign
