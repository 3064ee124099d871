#pragma once
/// @file laplacian_cost.hpp
/// The EGO-formation-style formation cost (the `ego_formation` baseline,
/// after the formation cost of EGO-formation, ZJU-FAST-Lab/Swarm-Formation),
/// as a cost term of our optimizer.
///
/// On the complete graph of the drones with edge weights
/// A_ab = |p_a - p_b|^2 (A_aa = 0), degrees D_a = sum_b A_ab and the
/// normalised Laplacian L = I - D^-1/2 A D^-1/2, the formation distance is
///
///   f(p) = || L(p) - L(p_des) ||_F^2 = sum_{a != b} (A_ab / sqrt(D_a D_b) - Ad_ab / sqrt(Dd_a Dd_b))^2
///
/// (the diagonal of L is identically 1). f is invariant to translation,
/// rotation and uniform scaling of either formation, not to relabelling.
///
/// Sampling: like J_v (core_penalty.hpp) at the control points: Q_k of this
/// drone against the other drones' trajectories at t_k = control_point_time(k)
/// on the shared clock (clamped to each trajectory's domain), for
/// k >= first_free; J = w_dt * sum_k f(t_k), w_dt = 1 (default) or dt.
/// Gradient with respect to this drone's control points only (the others'
/// trajectories are data), analytic:
///   df/dp_s = sum_{j != s} 2 (p_s - p_j) [2 G_sj / sqrt(D_s D_j) - S_s / D_s - S_j / D_j],
///   G = 2 (M - M_des), M_ab = A_ab / sqrt(D_a D_b), S_a = sum_b G_ab M_ab.
/// Drones whose trajectory is not known (null) are left out of the graph and
/// the desired Laplacian is taken over the same subset. A sample where a
/// degree vanishes (all known drones at one point) contributes 0.
#include "vcore/opt/cost_term.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation {

struct LaplacianFormationConfig {
  /// Multiply the sum over control points by dt (integral form).
  bool scale_by_knot_span = false;
};

class LaplacianFormationCost final : public opt::CostTerm {
 public:
  /// @param desired the desired formation, one position per drone (e.g.
  ///   FormationTemplate::offsets()); N >= 2, finite, no two equal.
  /// @param self this drone's index in `desired`.
  /// @throws ConfigError naming the field.
  LaplacianFormationCost(const Vec3List& desired, DroneId self, const LaplacianFormationConfig& config = {});

  /// Trajectory of drone j != self (not owned; null = unknown). O(1).
  /// Precondition: 0 <= j < size(), j != self (otherwise ignored).
  void set_trajectory(DroneId j, const spline::UniformBSpline* trajectory) noexcept;

  int size() const noexcept { return static_cast<int>(desired_.cols()); }
  DroneId self() const noexcept { return self_; }

  const char* name() const noexcept override { return "formation"; }
  /// Unweighted cost; adds the gradient for this drone's control points.
  /// No allocation (scratch sized at construction; not thread-safe), no throw.
  double evaluate(const opt::SplineView& s, ControlPoints& gradient) const override;
  /// Per point: every other drone's trajectory evaluated and the N x N
  /// normalised Laplacian formed (measured about 12x a simple term's cost
  /// at N = 4; docs/performance.md, "Work budgets").
  double work_per_point() const noexcept override { return 3.0 * size(); }

 private:
  ControlPoints desired_;
  DroneId self_;
  LaplacianFormationConfig config_;
  std::vector<const spline::UniformBSpline*> others_;
  // Scratch (mutable: evaluate is logically const).
  mutable ControlPoints p_, pd_;
  mutable Eigen::MatrixXd m_, md_;
  mutable Eigen::VectorXd d_, dd_, s_;
  mutable std::vector<int> active_;
};

/// f(p) of one configuration (eq. in the file comment) and, when
/// `grad_self` is not null, df/dp_self written into it. positions and
/// desired have the same size N >= 2. Returns 0 (and a zero gradient) when a
/// degree vanishes. Allocates: for tests and tools, not the hot path.
double laplacian_formation_distance(const Vec3List& positions, const Vec3List& desired, DroneId self,
                                    Vec3* grad_self = nullptr);

}  // namespace vcore::formation
