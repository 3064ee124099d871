#pragma once
/// @file core_planner.hpp
/// The virtual-core trajectory (paper section II-A, eq. 3):
///   min_Q J_core = lambda_s J_s + lambda_d J_d,
/// a uniform B-spline from the core start (eq. 1, or the current core state
/// for a re-plan) through optional via points (the guide point g_c of
/// section III-B) to the core goal (eq. 2). The core is non-physical: no
/// obstacle or swarm terms.
///
/// Method. (1) Initial guess: the polyline start -> vias -> goal flown with a
/// trapezoidal speed profile (cruise at `speed`, accelerate and brake at
/// guess_acc_fraction * max_acc, starting from the start speed along the
/// first leg, slowing at via corners so their turn stays within
/// corner_acc_fraction * max_acc), knot span dt ~ control_point_spacing / speed (shortened so an
/// integer number of spans fits). By default (CoreGuess::kControlPolygon)
/// control point i is the profile's point at its control-point (Greville)
/// time, which reproduces straight cruise exactly and bounds the control
/// polygon's speed and acceleration by the profile's; CoreGuess::kFitWaypoints
/// fits the profile sampled at the knots with spline::fit_waypoints instead
/// (it overshoots near a start at rest: measured 1.02-1.19x longer cores after
/// step 4). A start at rest holds the profile (p-1)/2 spans so the first p
/// control points sit at the start; the profile ends (p-1)/2 spans early so
/// the last p sit at the goal. (2) Boundary: the first p control points
/// are solved exactly from the start state (position, velocity,
/// acceleration; higher derivatives zero; at rest when not given), the last p
/// all equal the goal, so the core ends exactly at rest at the goal.
/// (3) Refinement: lambda_s J_s + lambda_d J_d by opt::Optimizer with those
/// 2p control points fixed (FeasibilityLimits {speed, max_acc, max_jerk}).
/// With a fixed duration J_s (jerk) trades the short ramps for speed
/// overshoot that the soft J_d (lambda_d = 0.1) does not hold back, so the
/// refined curve is kept only when after step 4 it is not slower than the
/// guess (kRefined), else the guess is returned (kRefineRejected). On
/// straight legs the guess wins; the refinement pays off at via corners.
/// (4) Guarantee: the speed norm is bounded by the largest control-polygon
/// velocity max_i |Q_{i+1} - Q_i| / dt (convex hull); when that bound
/// exceeds speed (1 + speed_tolerance), or the acceleration bound exceeds
/// max_acc (1 + speed_tolerance), the knot span is stretched until both hold
/// (the same path, flown slower), the start block is re-solved for the new dt
/// and the check repeated; if a start state makes that impossible the last
/// stretch keeps the control points and the start velocity shrinks by the
/// stretch factor (CorePlanResult::start_state_exact = false).
/// So |v(t)| <= speed (1 + speed_tolerance) everywhere, always.
#include <iosfwd>
#include <limits>
#include <optional>

#include "vcore/core/paper.hpp"
#include "vcore/core/types.hpp"
#include "vcore/opt/optimizer.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation {

/// How the initial guess is turned into control points.
enum class CoreGuess {
  /// Control point i = the profile's point at its control-point time (the
  /// Greville abscissa): exact on straight cruise, speed and acceleration of
  /// the control polygon bounded by the profile's. Default.
  kControlPolygon,
  /// spline::fit_waypoints of the profile sampled at the knots (least
  /// squares; overshoots near a start at rest, which step 4 then pays for).
  kFitWaypoints,
};
const char* to_string(CoreGuess g) noexcept;

struct CoreConfig {
  double speed = 1.0;     ///< core cruise speed v_c [m/s] (E1/E2: 1.0; E3: the drone speed), > 0
  double max_acc = 3.0;   ///< core acceleration limit [m/s^2] (the experiments' a_max, docs/scenarios.md), > 0
  /// Core jerk limit for J_d [m/s^3], > 0; infinity = off (EGO-Swarm: off).
  double max_jerk = std::numeric_limits<double>::infinity();
  int degree = 3;         ///< spline degree p, in [2, 7]
  double lambda_s = paper::kLambdaSmooth;  ///< weight of J_s (eq. 3; section IV-A: 1)
  double lambda_d = paper::kLambdaFeasibility;  ///< weight of J_d (eq. 3; section IV-A: 0.1)
  /// Distance between control points at cruise [m], > 0; dt = spacing / speed
  /// (EGO-Swarm's drones: 1.5 * 0.4 m = 0.6 m).
  double control_point_spacing = 0.6;
  /// The guess's trapezoid accelerates and brakes at this fraction of max_acc, in (0, 1].
  double guess_acc_fraction = 0.5;
  /// Corner speed limit of the guess: at a via point turning the unit
  /// direction by |d_out - d_in| the profile slows to
  /// corner_acc_fraction * max_acc * dt / |d_out - d_in| (the control
  /// polygon's acceleration there), in (0, 1].
  double corner_acc_fraction = 0.8;
  /// The core never exceeds speed (1 + tol) nor max_acc (1 + tol), >= 0.
  double speed_tolerance = 0.02;
  CoreGuess guess = CoreGuess::kControlPolygon;  ///< initial-guess construction
  bool refine = true;     ///< run the eq. 3 refinement (false: the guess only)
  opt::SolverConfig solver;  ///< refinement solver settings

  /// @throws ConfigError naming the field and value.
  void validate() const;
};

struct CoreRequest {
  Vec3 start = Vec3::Zero();                ///< p_v(t_s) (eq. 1) or the core's position at a re-plan [m]
  std::optional<Vec3> start_velocity;       ///< [m/s]; unset = at rest. Longer than speed is cut to speed.
  std::optional<Vec3> start_acceleration;   ///< [m/s^2]; unset = zero
  Vec3 goal = Vec3::Zero();                 ///< p_v(t_e) (eq. 2) [m]
  Vec3List via;                             ///< intermediate points in order (g_c of a re-plan) [m]
  double start_time = 0.0;                  ///< t_0 on the shared clock [s]
};

enum class CorePlanStatus {
  kRefined,        ///< guess + eq. 3 refinement (converged or approximate) is returned
  kFitOnly,        ///< refinement disabled (CoreConfig::refine = false): the guess
  kRefineFailed,   ///< the optimizer failed; the guess is returned
  /// The refined curve would need a larger stretch in step 4 (a slower
  /// core) than the guess; the guess is returned.
  kRefineRejected,
};
const char* to_string(CorePlanStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, CorePlanStatus s);

struct CorePlanResult {
  CorePlanStatus status = CorePlanStatus::kFitOnly;
  spline::UniformBSpline trajectory;  ///< the core trajectory Phi_c, starting at request.start_time
  opt::SolveResult solve;             ///< the refinement (when run)
  double path_length = 0.0;           ///< polyline length start -> vias -> goal [m]
  double guess_duration = 0.0;        ///< duration of the trapezoidal profile [s]
  double time_scale = 1.0;            ///< final dt / the guess's dt (> 1 when stretched by step 4)
  double max_speed_bound = 0.0;       ///< max_i |Q_{i+1} - Q_i| / dt of the result [m/s]
  double max_acc_bound = 0.0;         ///< max_i |Q_{i+2} - 2 Q_{i+1} + Q_i| / dt^2 [m/s^2]
  bool start_state_exact = true;      ///< the start position/velocity/acceleration are met exactly
};

/// Plans the core trajectory (eq. 3). Not a hot-path call (once at start,
/// and at core re-plans).
/// @throws ConfigError for an invalid config or non-finite request fields.
CorePlanResult plan_core(const CoreRequest& request, const CoreConfig& config);

/// Convenience: plan_core(request, config).trajectory.
spline::UniformBSpline plan_core(const CoreRequest& request);

}  // namespace vcore::formation
