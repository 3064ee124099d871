#pragma once
/// @file cost_term.hpp
/// A cost term of the trajectory optimizer (eq. 3 and 6). Each term is a
/// piece with an analytic gradient over the control points; the optimizer
/// sums weight * term. New terms (the virtual-core penalty J_v, a
/// baseline's formation cost) plug in without editing the optimizer.
#include "vcore/core/types.hpp"

namespace vcore::opt {

/// Read-only view of the spline being optimized.
struct SplineView {
  const ControlPoints& q;  ///< 3 x N control points
  int degree;              ///< p
  double knot_span;        ///< dt [s]
  double start_time;       ///< t_0 on the shared clock [s]
  /// Control points [0, first_free) are fixed by the start state and get
  /// no gradient (the optimizer ignores what a term writes there).
  int first_free;
};

class CostTerm {
 public:
  virtual ~CostTerm() = default;
  /// Short stable name, used in cost breakdowns ("smoothness", "core", ...).
  virtual const char* name() const noexcept = 0;
  /// Returns the unweighted cost and *adds* its gradient with respect to
  /// the control points into `gradient` (3 x N, same shape as s.q).
  /// Must not allocate in steady state, must not throw.
  virtual double evaluate(const SplineView& s, ControlPoints& gradient) const = 0;
  /// What one evaluate() costs per control point, relative to a simple
  /// term's (a few arithmetic operations on the point and its neighbours):
  /// the optimizer charges a work budget by it (vcore::WorkMeter,
  /// PlannerConfig::budget_clock = kWork). A term that evaluates other
  /// trajectories or solves something per point returns more.
  virtual double work_per_point() const noexcept { return 1.0; }
};

}  // namespace vcore::opt
