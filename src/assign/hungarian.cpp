// Hungarian algorithm: potentials u (rows), v (columns); rows are added one
// at a time and matched along a shortest augmenting path in the reduced
// costs c_ij - u_i - v_j (Dijkstra-like, dense). O(n^2 m) for n <= m.
#include "vcore/assign/hungarian.hpp"

#include <limits>

#include "vcore/core/error.hpp"

namespace vcore::assign {

const std::vector<int>& HungarianSolver::solve(const Eigen::MatrixXd& cost) {
  if (!cost.allFinite()) throw InvalidArgument("solve_assignment: every cost entry must be finite");
  const int rows = static_cast<int>(cost.rows());
  const int cols = static_cast<int>(cost.cols());
  result_.assign(static_cast<std::size_t>(rows), -1);
  if (rows == 0 || cols == 0) return result_;
  if (rows <= cols) {
    solve_rows_le_cols(cost, false);
  } else {
    solve_rows_le_cols(cost, true);
  }
  return result_;
}

void HungarianSolver::solve_rows_le_cols(const Eigen::MatrixXd& c, bool transposed) {
  // Work on an n x m view with n <= m: a(i, j) = c(i, j) or c(j, i).
  const int n = static_cast<int>(transposed ? c.cols() : c.rows());
  const int m = static_cast<int>(transposed ? c.rows() : c.cols());
  // Row-major copy: the inner loop below walks one row contiguously.
  a_.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(m));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j)
      a_[static_cast<std::size_t>(i) * m + j] = transposed ? c(j, i) : c(i, j);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based: index 0 of the column arrays is a virtual column holding the
  // row being inserted.
  u_.assign(static_cast<std::size_t>(n + 1), 0.0);
  v_.assign(static_cast<std::size_t>(m + 1), 0.0);
  match_col_.assign(static_cast<std::size_t>(m + 1), 0);  // row (1-based) matched to column j, 0 = none
  way_.assign(static_cast<std::size_t>(m + 1), 0);
  min_to_.resize(static_cast<std::size_t>(m + 1));
  used_.resize(static_cast<std::size_t>(m + 1));
  for (int i = 1; i <= n; ++i) {
    match_col_[0] = i;
    int j0 = 0;
    std::fill(min_to_.begin(), min_to_.end(), kInf);
    std::fill(used_.begin(), used_.end(), 0);
    do {
      used_[j0] = 1;
      const int i0 = match_col_[j0];
      double delta = kInf;
      int j1 = 0;
      const double* row = a_.data() + static_cast<std::size_t>(i0 - 1) * m;
      const double u_i0 = u_[i0];
      for (int j = 1; j <= m; ++j) {
        if (used_[j]) continue;
        const double cur = row[j - 1] - u_i0 - v_[j];
        if (cur < min_to_[j]) {
          min_to_[j] = cur;
          way_[j] = j0;
        }
        if (min_to_[j] < delta) {
          delta = min_to_[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used_[j]) {
          u_[match_col_[j]] += delta;
          v_[j] -= delta;
        } else {
          min_to_[j] -= delta;
        }
      }
      j0 = j1;
    } while (match_col_[j0] != 0);
    // Augment along the stored path.
    do {
      const int j1 = way_[j0];
      match_col_[j0] = match_col_[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m; ++j) {
    const int i = match_col_[j];
    if (i == 0) continue;
    if (transposed) {
      result_[static_cast<std::size_t>(j - 1)] = i - 1;  // original row j-1 -> original column i-1
    } else {
      result_[static_cast<std::size_t>(i - 1)] = j - 1;
    }
  }
}

std::vector<int> solve_assignment(const Eigen::MatrixXd& cost) {
  HungarianSolver solver;
  return solver.solve(cost);
}

double assignment_cost(const Eigen::MatrixXd& cost, const std::vector<int>& assignment) {
  double sum = 0.0;
  for (std::size_t r = 0; r < assignment.size(); ++r)
    if (assignment[r] >= 0) sum += cost(static_cast<Eigen::Index>(r), assignment[r]);
  return sum;
}

}  // namespace vcore::assign
