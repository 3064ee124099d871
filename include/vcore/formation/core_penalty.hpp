#pragma once
/// @file core_penalty.hpp
/// The virtual-core penalty J_v (paper eq. 4-5) as a cost term of the
/// drone optimizer (eq. 6, weight lambda_v = 0.5).
///
/// Discretisation (our choice, documented): J_v is sampled at the control
/// points, as the paper says ("J_v constrains control points within the
/// vicinity of the virtual core") and as EGO-Swarm samples its swarm cost.
/// Control point Q_j is compared with the core at the time it mainly shapes,
/// t_j = control_point_time(j) = t_0 + (j - (p-1)/2) dt, on the shared clock:
///
///   J_v = w_dt * sum_{j >= first_free} h(d_j),  d_j = |Q_j - p_v(t_j)|  (eq. 5)
///   h(d) = (d - R)^2 for d > R, 0 otherwise                              (eq. 4)
///
/// with w_dt = 1 by default (an unscaled sum, the convention of every other
/// EGO-Swarm term the paper's weights were tuned with), or w_dt = dt when
/// CorePenaltyConfig::scale_by_knot_span is set, which makes J_v the
/// rectangle-rule approximation of the time integral of eq. 4. Fixed control
/// points (j < first_free) are constant and are left out. The core position
/// is clamped to the core's time domain (before its start it is at its start,
/// after its end it rests at its goal). Gradient: dJ/dQ_j = 2 w_dt (d_j - R)
/// (Q_j - p_v(t_j)) / d_j, C^1 at d = R.
#include <vector>

#include "vcore/opt/cost_term.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation {

struct CorePenaltyConfig {
  /// R [m], the clustering radius (FormationTemplate::radius()); > 0.
  double radius = 1.0;
  /// Multiply the sum by the knot span dt (integral of eq. 4) instead of
  /// the unscaled sum (default, EGO-Swarm convention).
  bool scale_by_knot_span = false;
};

class CorePenalty final : public opt::CostTerm {
 public:
  /// @param core the current core trajectory (not owned; may be null = no
  ///   core yet, cost 0). Must outlive the term or be replaced by set_core.
  /// @throws ConfigError when config.radius is not finite and > 0.
  explicit CorePenalty(const CorePenaltyConfig& config, const spline::UniformBSpline* core = nullptr);

  /// Point at a new core trajectory (a core re-plan): O(1), no allocation.
  void set_core(const spline::UniformBSpline* core) noexcept { core_ = core; }
  const spline::UniformBSpline* core() const noexcept { return core_; }
  /// @throws ConfigError when r is not finite and > 0.
  void set_radius(double r);
  double radius() const noexcept { return config_.radius; }

  const char* name() const noexcept override { return "core"; }
  /// Unweighted J_v; adds dJ_v/dQ into `gradient`. No allocation once a
  /// problem of the size was seen, no throw. The core positions p_v(t_j)
  /// are kept between calls for the same control-point times and the same
  /// core (its control points compared exactly, so a core changed in place
  /// is seen too): an optimizer's evaluations of one solve compute them once.
  /// Not thread-safe (the kept positions); one per drone.
  double evaluate(const opt::SplineView& s, ControlPoints& gradient) const override;

 private:
  /// Makes at_ hold the core at the control-point times of `s`.
  void update_positions(const opt::SplineView& s) const;

  CorePenaltyConfig config_;
  const spline::UniformBSpline* core_ = nullptr;
  // The kept core positions and what they were computed for.
  mutable std::vector<Vec3> at_;
  mutable ControlPoints for_core_q_;
  mutable const spline::UniformBSpline* for_core_ = nullptr;
  mutable double for_core_t0_ = 0.0, for_core_dt_ = 0.0, for_t0_ = 0.0, for_dt_ = 0.0;
  mutable int for_core_degree_ = -1, for_degree_ = -1, for_first_ = -1, for_n_ = -1;
};

}  // namespace vcore::formation
