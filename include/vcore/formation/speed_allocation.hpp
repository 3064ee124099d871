#pragma once
/// @file speed_allocation.hpp
/// Dynamic maximum speed allocation (paper section II-C, eq. 7-10).
///
/// Every check, a drone looks at the future check time t + T_d:
///   p_i   = p_i(t + T_d) on its current trajectory,
///   p_des = p_v(t + T_d) + offset_i                  (formation template),
///   u     = unit direction of the core's motion at t + T_d,
///   e_dev = |u . (p_des - p_i)|                       (eq. 7),
///   theta = angle(u, p_des - p_i): theta <= pi/2 means the slot lies ahead
///           of the drone along the swarm's motion, i.e. the drone is BEHIND
///           the core and must speed up; theta > pi/2: it is AHEAD, slow down.
///   T_i,core = |p_i(t) - p_i(t + T_d)| / v_c,avg       (eq. 8), v_c,avg = core
///           arc length over [t, t + T_d] / T_d,
///   sigma_paper = (L / T_i,core) / v_i,avg             (eq. 10), L = arc length
///           of the drone's trajectory over [t, t + T_d], v_i,avg = L / T_d.
///   v_des = min(sigma v, mu_max)  e_dev > tau, theta <= pi/2  (eq. 9, speed up)
///           max(sigma v, mu_min)  e_dev > tau, theta >  pi/2  (slow down)
///           v                     otherwise
///   dt'   = dt * v / v_des                                    (section II-C)
///
/// Our reading of eq. 10, and what we implement by default. Substituting,
/// sigma_paper = T_d / T_i,core = (v_c,avg T_d) / |p_i(t) - p_i(t + T_d)|:
/// the distance the core covers in the window over the distance the drone
/// covers. That only matches the drone's *pace* to the core's; it never
/// removes a gap that already exists at t (a drone 1 m behind that matches
/// the core's speed stays 1 m behind forever, contradicting Fig. 9 where
/// |e_dev| converges below 0.2 m), and once the paces match it is 1 while
/// e_dev stays above tau. So by default (SigmaRule::kCloseGap) we use the
/// ratio that brings the drone to its slot at t + T_d:
///   sigma = (L + e_s) / L,  e_s = u . (p_des - p_i)  (signed: > 0 behind),
/// i.e. the drone must fly L + e_s instead of L in the same T_d, so all its
/// speeds scale by sigma. It is >= 1 behind and <= 1 ahead, so the two
/// branches of eq. 9 always push the right way; it coincides with
/// sigma_paper when the drone is on its slot at time t and flies straight.
/// SigmaRule::kPaper computes eq. 10 literally (for ablations); both values
/// are reported.
///
/// Which "v_i,max". sigma is a ratio to the drone's *current* motion, so it
/// multiplies the maximum speed the current trajectory was planned with
/// (SpeedAllocationInput::v_max_current; the paper's original v_i,max at the
/// first check). dt' = dt * v_current / v_des then scales every speed of the
/// trajectory by exactly v_des / v_current. In the third case ("others",
/// e_dev <= tau) we keep the current limit by default (WithinTolerance::
/// kKeepCurrent): restoring the original v_i,max (kRestoreNominal, the
/// literal eq. 9) makes a slow drone that just caught up fall behind again at
/// its old pace, a limit cycle of amplitude ~tau instead of convergence.
///
/// mu_max / mu_min. The paper gives no values. They must be absolute speeds
/// that bracket the core's pace (in E1 the 0.5 m/s drone has to exceed the
/// 1.0 m/s core to catch up), so we take
///   v_ref  = max(v_i,max (nominal), v_c,avg),
///   mu_max = min(mu_max_factor * v_ref, speed_ceiling),  mu_max_factor = 1.5,
///   mu_min = mu_min_factor * v_ref,                      mu_min_factor = 0.3.
/// Both are reported in the result, and bound v_des in both cases of eq. 9
/// (the paper bounds a speed-up by mu_max and a slow-down by mu_min only;
/// its literal sigma is not always < 1 for a drone ahead).
///
/// Degenerate inputs never throw (this runs every check): a missing or
/// non-finite input returns kInvalidInput and leaves the speed unchanged; a
/// core that does not move in the window (no direction u, e.g. parked at its
/// goal) returns kCoreStopped with v_des = the nominal v_i,max; a drone whose
/// trajectory does not move in the window (L ~ 0, sigma undefined) returns
/// kDroneStationary with v_des = the nominal v_i,max. p_i(t + T_d) is taken
/// literally on the current trajectory, clamped to its end (the drone rests
/// at its local goal if it is not re-planned).
#include <iosfwd>
#include <limits>
#include <optional>

#include "vcore/core/paper.hpp"
#include "vcore/core/types.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation {

/// How sigma of eq. 9 is computed (see the file comment).
enum class SigmaRule {
  kCloseGap,  ///< sigma = (L + e_s) / L: reach the slot at t + T_d (default)
  kPaper,     ///< sigma = (L / T_i,core) / v_i,avg, eq. 10 literally
};

/// What the third case of eq. 9 returns.
enum class WithinTolerance {
  kKeepCurrent,     ///< v_des = the current limit (default)
  kRestoreNominal,  ///< v_des = the original v_i,max (literal)
};

/// The branch of eq. 9 taken (or why none was).
enum class SpeedAllocationCase {
  kSpeedUp,          ///< e_dev > tau, theta <= pi/2: drone behind its slot (case 1)
  kSlowDown,         ///< e_dev > tau, theta > pi/2: drone ahead of its slot (case 2)
  kWithinTolerance,  ///< e_dev <= tau (case 3)
  kCoreStopped,      ///< the core does not move in the window: no direction u
  kDroneStationary,  ///< the drone's trajectory does not move in the window: sigma undefined
  kInvalidInput,     ///< null or empty spline, non-finite value or v_max <= 0: nothing changed
};

const char* to_string(SpeedAllocationCase c) noexcept;
std::ostream& operator<<(std::ostream& os, SpeedAllocationCase c);
const char* to_string(SigmaRule r) noexcept;
const char* to_string(WithinTolerance w) noexcept;

struct SpeedAllocationConfig {
  double tau = paper::kDeviationTau;         ///< deviation threshold tau [m] (section IV-A), >= 0
  double check_horizon = paper::kCheckHorizon;   ///< T_d [s] (section IV-A), > 0
  double mu_max_factor = 1.5;      ///< mu_max = factor * v_ref (see file comment), >= 1
  double mu_min_factor = 0.3;      ///< mu_min = factor * v_ref, in (0, 1]
  /// Absolute cap on mu_max [m/s] (the platform's top speed), > 0; infinity = none.
  double speed_ceiling = std::numeric_limits<double>::infinity();
  /// Core slower than this on average over the window counts as stopped [m/s], > 0.
  double min_core_speed = 1e-3;
  /// Drone trajectory shorter than this over the window counts as stationary [m], > 0.
  double min_drone_path = 1e-3;
  SigmaRule sigma_rule = SigmaRule::kCloseGap;
  WithinTolerance within_tolerance = WithinTolerance::kKeepCurrent;

  /// @throws ConfigError naming the field and value.
  void validate() const;
};

struct SpeedAllocationInput {
  double now = 0.0;                                    ///< t [s], shared clock
  const spline::UniformBSpline* trajectory = nullptr;  ///< the drone's current trajectory (not owned)
  const spline::UniformBSpline* core = nullptr;        ///< the core trajectory (not owned)
  Vec3 offset = Vec3::Zero();                          ///< the drone's formation offset [m]
  double v_max_nominal = 0.0;  ///< original v_i,max [m/s], > 0
  /// Limit the current trajectory was planned with [m/s]; unset = v_max_nominal.
  std::optional<double> v_max_current;
};

struct SpeedAllocationResult {
  SpeedAllocationCase status = SpeedAllocationCase::kInvalidInput;
  double e_dev = 0.0;        ///< eq. 7 [m] (>= 0)
  double e_signed = 0.0;     ///< u . (p_des - p_i) [m]; > 0 behind, < 0 ahead
  double theta = 0.0;        ///< angle(u, p_des - p_i) [rad] in [0, pi]; 0 when p_des = p_i
  double t_core = 0.0;       ///< T_i,core, eq. 8 [s] (0 if undefined)
  double sigma = 1.0;        ///< the sigma used (per config.sigma_rule)
  double sigma_paper = 1.0;  ///< eq. 10 literally (1 if undefined)
  double path_length = 0.0;  ///< L [m]
  double drone_avg_speed = 0.0;  ///< v_i,avg = L / T_d [m/s]
  double core_avg_speed = 0.0;   ///< v_c,avg [m/s]
  double mu_max = 0.0, mu_min = 0.0;  ///< limits used [m/s]
  bool clamped = false;      ///< sigma v was cut by mu_max / mu_min
  double v_current = 0.0;    ///< current limit [m/s]
  double v_des = 0.0;        ///< v_i,max^des [m/s]
  double knot_span = 0.0;    ///< dt' = dt v_current / v_des [s] (dt of the input trajectory when unchanged)
  Vec3 position = Vec3::Zero();          ///< p_i(t + T_d) [m]
  Vec3 desired_position = Vec3::Zero();  ///< p_i,des(t + T_d) [m]
  Vec3 direction = Vec3::Zero();         ///< u (zero when the core is stopped)

  /// True when the trajectory should be re-timed / re-planned with v_des.
  bool changed() const noexcept { return v_des != v_current; }
};

/// One check of the dynamic maximum speed allocation (eq. 7-10).
/// Never throws, no allocation. `config` must have passed validate().
SpeedAllocationResult allocate_speed(const SpeedAllocationInput& input, const SpeedAllocationConfig& config = {});

}  // namespace vcore::formation
