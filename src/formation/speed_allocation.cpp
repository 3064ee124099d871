#include "vcore/formation/speed_allocation.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

#include "vcore/core/error.hpp"

namespace vcore::formation {

const char* to_string(SpeedAllocationCase c) noexcept {
  switch (c) {
    case SpeedAllocationCase::kSpeedUp: return "speed_up";
    case SpeedAllocationCase::kSlowDown: return "slow_down";
    case SpeedAllocationCase::kWithinTolerance: return "within_tolerance";
    case SpeedAllocationCase::kCoreStopped: return "core_stopped";
    case SpeedAllocationCase::kDroneStationary: return "drone_stationary";
    case SpeedAllocationCase::kInvalidInput: return "invalid_input";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, SpeedAllocationCase c) { return os << to_string(c); }

const char* to_string(SigmaRule r) noexcept {
  switch (r) {
    case SigmaRule::kCloseGap: return "close_gap";
    case SigmaRule::kPaper: return "paper";
  }
  return "?";
}

const char* to_string(WithinTolerance w) noexcept {
  switch (w) {
    case WithinTolerance::kKeepCurrent: return "keep_current";
    case WithinTolerance::kRestoreNominal: return "restore_nominal";
  }
  return "?";
}

namespace {

constexpr double kHalfPi = 1.5707963267948966;

bool config_ok(const SpeedAllocationConfig& c) noexcept {
  return std::isfinite(c.tau) && c.tau >= 0.0 && std::isfinite(c.check_horizon) && c.check_horizon > 0.0 &&
         std::isfinite(c.mu_max_factor) && c.mu_max_factor >= 1.0 && std::isfinite(c.mu_min_factor) &&
         c.mu_min_factor > 0.0 && c.mu_min_factor <= 1.0 && !std::isnan(c.speed_ceiling) &&
         c.speed_ceiling > 0.0 && std::isfinite(c.min_core_speed) && c.min_core_speed > 0.0 &&
         std::isfinite(c.min_drone_path) && c.min_drone_path > 0.0;
}

}  // namespace

void SpeedAllocationConfig::validate() const {
  require(std::isfinite(tau) && tau >= 0.0, "SpeedAllocationConfig.tau", tau, "must be finite and >= 0");
  require(std::isfinite(check_horizon) && check_horizon > 0.0, "SpeedAllocationConfig.check_horizon",
          check_horizon, "must be finite and > 0");
  require(std::isfinite(mu_max_factor) && mu_max_factor >= 1.0, "SpeedAllocationConfig.mu_max_factor",
          mu_max_factor, "must be finite and >= 1");
  require(std::isfinite(mu_min_factor) && mu_min_factor > 0.0 && mu_min_factor <= 1.0,
          "SpeedAllocationConfig.mu_min_factor", mu_min_factor, "must be in (0, 1]");
  require(!std::isnan(speed_ceiling) && speed_ceiling > 0.0, "SpeedAllocationConfig.speed_ceiling",
          speed_ceiling, "must be > 0 (infinity = none)");
  require(std::isfinite(min_core_speed) && min_core_speed > 0.0, "SpeedAllocationConfig.min_core_speed",
          min_core_speed, "must be finite and > 0");
  require(std::isfinite(min_drone_path) && min_drone_path > 0.0, "SpeedAllocationConfig.min_drone_path",
          min_drone_path, "must be finite and > 0");
}

SpeedAllocationResult allocate_speed(const SpeedAllocationInput& in, const SpeedAllocationConfig& c) {
  SpeedAllocationResult r;
  const double v_cur = in.v_max_current ? *in.v_max_current : in.v_max_nominal;
  r.v_current = v_cur;
  r.v_des = v_cur;
  const bool valid = config_ok(c) && in.trajectory != nullptr && in.core != nullptr && !in.trajectory->empty() &&
                     !in.core->empty() && std::isfinite(in.now) && in.offset.allFinite() &&
                     std::isfinite(in.v_max_nominal) && in.v_max_nominal > 0.0 && std::isfinite(v_cur) &&
                     v_cur > 0.0;
  if (!valid) {
    r.status = SpeedAllocationCase::kInvalidInput;
    r.knot_span = (in.trajectory != nullptr && !in.trajectory->empty()) ? in.trajectory->knot_span() : 0.0;
    return r;
  }
  const spline::UniformBSpline& traj = *in.trajectory;
  const spline::UniformBSpline& core = *in.core;
  const double dt = traj.knot_span();
  r.knot_span = dt;
  const double t = in.now, Td = c.check_horizon, tc = t + Td;

  // Positions at the check time (eq. 7).
  r.position = traj.position(tc);
  r.desired_position = core.position(tc) + in.offset;
  const Vec3 gap = r.desired_position - r.position;  // p_des - p_i

  // Average speeds over the window (eq. 8, 10).
  r.core_avg_speed = core.arc_length(t, tc) / Td;
  r.path_length = traj.arc_length(t, tc);
  r.drone_avg_speed = r.path_length / Td;
  const double v_ref = std::max(in.v_max_nominal, r.core_avg_speed);
  r.mu_max = std::min(c.mu_max_factor * v_ref, c.speed_ceiling);
  r.mu_min = std::min(c.mu_min_factor * v_ref, r.mu_max);

  const auto finish = [&](double v_des) {
    r.v_des = v_des;
    r.knot_span = dt * v_cur / v_des;  // dt' = dt v_max / v_des
    return r;
  };

  // Direction u of the core's motion at the check time; when the core has
  // just come to rest there, the direction of its displacement in the window.
  if (!(r.core_avg_speed >= c.min_core_speed)) {
    r.status = SpeedAllocationCase::kCoreStopped;
    return finish(in.v_max_nominal);
  }
  Vec3 u = core.velocity(tc);
  if (!(u.norm() > 1e-9)) u = core.position(tc) - core.position(t);
  if (!(u.norm() > 1e-12) || !u.allFinite()) {
    r.status = SpeedAllocationCase::kCoreStopped;
    return finish(in.v_max_nominal);
  }
  u.normalize();
  r.direction = u;

  r.e_signed = u.dot(gap);
  r.e_dev = std::abs(r.e_signed);  // eq. 7
  const double gap_norm = gap.norm();
  r.theta = gap_norm > 1e-12 ? std::acos(std::clamp(r.e_signed / gap_norm, -1.0, 1.0)) : 0.0;

  // eq. 8 and 10 (literal), reported whatever the rule.
  const double chord = (traj.position(t) - r.position).norm();
  r.t_core = chord / r.core_avg_speed;
  if (r.path_length < c.min_drone_path) {
    r.status = SpeedAllocationCase::kDroneStationary;
    return finish(in.v_max_nominal);
  }
  r.sigma_paper = r.t_core > 1e-12 ? (r.path_length / r.t_core) / r.drone_avg_speed : 1.0;
  r.sigma = c.sigma_rule == SigmaRule::kPaper ? r.sigma_paper : (r.path_length + r.e_signed) / r.path_length;

  if (!(r.e_dev > c.tau)) {
    r.status = SpeedAllocationCase::kWithinTolerance;
    return finish(c.within_tolerance == WithinTolerance::kKeepCurrent ? v_cur : in.v_max_nominal);
  }
  const double v_scaled = r.sigma * v_cur;
  // Eq. 9 bounds a speed-up by mu_max and a slow-down by mu_min only; the
  // literal sigma of eq. 10 is not < 1 for a drone ahead of its slot (nor
  // > 1 for one behind), and a slow-down "floored by mu_min" then grew the
  // limit without bound (379 539 m/s in an E4 trial of the paper profile,
  // and a 55 184-point replan that ran 5 s). Both cases stay in
  // [mu_min, mu_max].
  const double v_des = std::clamp(v_scaled, r.mu_min, r.mu_max);
  r.clamped = v_des != v_scaled;
  r.status = r.theta <= kHalfPi ? SpeedAllocationCase::kSpeedUp     // behind: speed up
                                : SpeedAllocationCase::kSlowDown;   // ahead: slow down
  return finish(v_des);
}

}  // namespace vcore::formation
