#include "vcore/opt/local_planner.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>

#include "vcore/spline/fit.hpp"
#include "work_units.hpp"

namespace vcore::opt {

const char* to_string(PlanStatus s) noexcept {
  switch (s) {
    case PlanStatus::kSafe: return "safe";
    case PlanStatus::kApproximate: return "approximate";
    case PlanStatus::kFailed: return "failed";
  }
  return "?";
}
std::ostream& operator<<(std::ostream& os, PlanStatus s) { return os << to_string(s); }

const char* to_string(BudgetClock c) noexcept {
  switch (c) {
    case BudgetClock::kCpuTime: return "cpu";
    case BudgetClock::kWork: return "work";
  }
  return "?";
}

const char* to_string(PlanFailure f) noexcept {
  switch (f) {
    case PlanFailure::kNone: return "none";
    case PlanFailure::kInvalidRequest: return "invalid_request";
    case PlanFailure::kStartInObstacle: return "start_in_obstacle";
    case PlanFailure::kGoalOutsideMap: return "goal_outside_map";
    case PlanFailure::kGoalInObstacle: return "goal_in_obstacle";
    case PlanFailure::kNoPath: return "no_path";
    case PlanFailure::kOptimizerFailed: return "optimizer_failed";
    case PlanFailure::kCollision: return "collision";
    case PlanFailure::kLimitsExceeded: return "limits_exceeded";
    case PlanFailure::kTimeBudget: return "time_budget";
    case PlanFailure::kDroneConflict: return "drone_conflict";
  }
  return "?";
}
std::ostream& operator<<(std::ostream& os, PlanFailure f) { return os << to_string(f); }

namespace {
bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }
bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace

void PlannerConfig::validate() const {
  require(finite_nonneg(lambda_s), "PlannerConfig.lambda_s", lambda_s, "must be finite and >= 0");
  require(finite_nonneg(lambda_d), "PlannerConfig.lambda_d", lambda_d, "must be finite and >= 0");
  require(finite_nonneg(lambda_c), "PlannerConfig.lambda_c", lambda_c, "must be finite and >= 0");
  require(finite_nonneg(lambda_w), "PlannerConfig.lambda_w", lambda_w, "must be finite and >= 0");
  require(finite_pos(lambda_terminal), "PlannerConfig.lambda_terminal", lambda_terminal, "must be finite and > 0");
  require(finite_pos(max_vel), "PlannerConfig.max_vel", max_vel, "must be finite and > 0");
  require(finite_pos(max_acc), "PlannerConfig.max_acc", max_acc, "must be finite and > 0");
  require(!std::isnan(max_jerk) && max_jerk > 0.0, "PlannerConfig.max_jerk", max_jerk, "must be > 0 (inf = off)");
  require(finite_pos(control_point_spacing), "PlannerConfig.control_point_spacing", control_point_spacing,
          "must be finite and > 0");
  require(finite_pos(obstacle_clearance), "PlannerConfig.obstacle_clearance", obstacle_clearance,
          "must be finite and > 0");
  require(finite_nonneg(seen_prefix_reaction), "PlannerConfig.seen_prefix_reaction", seen_prefix_reaction,
          "must be finite and >= 0");
  require(finite_nonneg(seen_prefix_rest_speed), "PlannerConfig.seen_prefix_rest_speed", seen_prefix_rest_speed,
          "must be finite and >= 0");
  require(finite_pos(swarm_clearance), "PlannerConfig.swarm_clearance", swarm_clearance, "must be finite and > 0");
  require(finite_pos(swarm_z_scale), "PlannerConfig.swarm_z_scale", swarm_z_scale, "must be finite and > 0");
  require(swarm_check_fraction > 0.0 && swarm_check_fraction <= 1.0, "PlannerConfig.swarm_check_fraction",
          swarm_check_fraction, "must be in (0, 1]");
  require(finite_pos(planning_horizon), "PlannerConfig.planning_horizon", planning_horizon, "must be finite and > 0");
  require(max_rebounds >= 0, "PlannerConfig.max_rebounds", max_rebounds, "must be >= 0");
  require(max_weight_raises >= 0, "PlannerConfig.max_weight_raises", max_weight_raises, "must be >= 0");
  require(std::isfinite(weight_raise_factor) && weight_raise_factor > 1.0, "PlannerConfig.weight_raise_factor",
          weight_raise_factor, "must be finite and > 1");
  require(std::isfinite(reallocation_feasibility_factor) && reallocation_feasibility_factor >= 1.0,
          "PlannerConfig.reallocation_feasibility_factor", reallocation_feasibility_factor, "must be finite and >= 1");
  require(max_time_reallocations >= 0, "PlannerConfig.max_time_reallocations", max_time_reallocations, "must be >= 0");
  require(std::isfinite(approximate_limit_ratio) && approximate_limit_ratio >= 1.0, "PlannerConfig.approximate_limit_ratio",
          approximate_limit_ratio, "must be finite and >= 1");
  require(std::isfinite(check_speed_factor) && check_speed_factor >= 1.0, "PlannerConfig.check_speed_factor",
          check_speed_factor, "must be finite and >= 1");
  require(finite_nonneg(reallocation_tolerance), "PlannerConfig.reallocation_tolerance", reallocation_tolerance,
          "must be finite and >= 0");
  require(degree >= 1 && degree <= spline::kMaxDegree, "PlannerConfig.degree", degree, "must be in [1, 15]");
  require(finite_nonneg(check_step), "PlannerConfig.check_step", check_step, "must be finite and >= 0 (0 = auto)");
  require(safe_fraction > 0.0 && safe_fraction <= 1.0, "PlannerConfig.safe_fraction", safe_fraction,
          "must be in (0, 1]");
  require(finite_pos(anchor_relevance), "PlannerConfig.anchor_relevance", anchor_relevance, "must be finite and > 0");
  require(finite_pos(time_budget_ms), "PlannerConfig.time_budget_ms", time_budget_ms, "must be finite and > 0");
  require(finite_nonneg(conflict_distance), "PlannerConfig.conflict_distance", conflict_distance,
          "must be finite and >= 0 (0 = off)");
  if (min_altitude)
    require(std::isfinite(*min_altitude), "PlannerConfig.min_altitude", *min_altitude, "must be finite when set");
  if (max_altitude)
    require(std::isfinite(*max_altitude), "PlannerConfig.max_altitude", *max_altitude, "must be finite when set");
  if (min_altitude && max_altitude)
    require(*max_altitude > *min_altitude, "PlannerConfig.max_altitude", *max_altitude, "must be above min_altitude");
  require(finite_nonneg(lambda_altitude), "PlannerConfig.lambda_altitude", lambda_altitude, "must be finite and >= 0");
  require(finite_nonneg(altitude_margin), "PlannerConfig.altitude_margin", altitude_margin, "must be finite and >= 0");
  require(topology.max_detours >= 0 && topology.max_detours <= 8, "PlannerConfig.topology.max_detours",
          topology.max_detours, "must be in [0, 8]");
  require(finite_pos(topology.max_detour_distance), "PlannerConfig.topology.max_detour_distance",
          topology.max_detour_distance, "must be finite and > 0");
  require(finite_nonneg(topology.detour_clearance), "PlannerConfig.topology.detour_clearance",
          topology.detour_clearance, "must be finite and >= 0");
  require(finite_pos(creep.speed), "PlannerConfig.creep.speed", creep.speed, "must be finite and > 0");
  require(finite_pos(creep.length), "PlannerConfig.creep.length", creep.length, "must be finite and > 0");
  require(creep.budget_share >= 0.0 && creep.budget_share < 1.0, "PlannerConfig.creep.budget_share",
          creep.budget_share, "must be in [0, 1)");
  require(creep.min_attempt >= 0, "PlannerConfig.creep.min_attempt", creep.min_attempt, "must be >= 0");
  astar.validate();
  solver.validate();
}

std::optional<double> first_collision(const spline::UniformBSpline& traj, const map::OccupancyMap& map, double t0,
                                      double t1, double step, bool outside_is_collision) {
  if (traj.empty() || !(step > 0.0) || !std::isfinite(t0) || !std::isfinite(t1)) return std::nullopt;
  t0 = std::max(t0, traj.start_time());
  t1 = std::min(t1, traj.end_time());
  const Box3 b = map.bounds();
  auto hit = [&](const Vec3& x) { return (outside_is_collision && !b.contains(x)) || map.is_occupied(x); };
  for (double t = t0; t < t1; t += step)
    if (hit(traj.position(t))) return t;
  if (t1 >= t0 && hit(traj.position(t1))) return t1;
  return std::nullopt;
}

double edge_exit_time(const spline::UniformBSpline& traj, const map::OccupancyMap& map, double leave_within,
                      double step) {
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  if (traj.empty() || !(step > 0.0) || !(leave_within >= 0.0)) return kNone;
  double arc = 0.0;
  bool entered = false;
  Vec3 last = traj.position(traj.start_time());
  for (double u = traj.start_time(); u <= traj.end_time(); u += step) {
    const Vec3 x = traj.position(u);
    arc += (x - last).norm();
    last = x;
    if (arc > leave_within) return kNone;
    if (map.is_occupied(x)) {
      if (map.raw_state(x) == map::CellState::kOccupied) return kNone;
      entered = true;
    } else if (entered) {
      return u;
    }
  }
  return kNone;
}

namespace {
/// Axis-aligned box of the control points that shape `s` on [ta, tb]
/// (clamped to its domain): by the convex-hull property the curve there,
/// and every clamped evaluation, lies inside it.
void hull_box(const spline::UniformBSpline& s, double ta, double tb, Vec3& lo, Vec3& hi) {
  const double t0 = s.start_time(), dt = s.knot_span();
  const int segs = s.num_segments(), p = s.degree();
  auto segment = [&](double t) {
    const double f = std::floor((std::clamp(t, t0, s.end_time()) - t0) / dt);
    return f >= 0.0 ? std::min(static_cast<int>(f), segs - 1) : 0;  // (NaN -> 0)
  };
  const int k0 = segment(ta), k1 = segment(tb);
  const ControlPoints& q = s.control_points();
  lo = hi = q.col(k0);
  for (int i = k0 + 1; i <= k1 + p; ++i) {
    lo = lo.cwiseMin(q.col(i));
    hi = hi.cwiseMax(q.col(i));
  }
}
double box_gap2(const Vec3& alo, const Vec3& ahi, const Vec3& blo, const Vec3& bhi) {
  const Vec3 g = (blo - ahi).cwiseMax(alo - bhi).cwiseMax(0.0);
  return g.squaredNorm();
}
}  // namespace

std::optional<Conflict> first_conflict(const spline::UniformBSpline& traj, const std::vector<Neighbour>& neighbours,
                                       double t0, double t1, double step, double min_distance, ConflictRule rule) {
  if (traj.empty() || neighbours.empty() || !(step > 0.0) || !std::isfinite(t0) || !std::isfinite(t1))
    return std::nullopt;
  t0 = std::max(t0, traj.start_time());
  t1 = std::min(t1, traj.end_time());
  if (t1 < t0) return std::nullopt;
  // The samples go through windows of kWindow seconds; in each, only the
  // neighbours whose hull box over the window comes within reach of this
  // trajectory's are evaluated (the others cannot conflict there: the same
  // answer as checking all, at a fraction of the evaluations in a large
  // swarm).
  constexpr double kWindow = 0.5, kPad = 1e-6;
  constexpr double kStartTolerance = 1e-3;  // [m] ConflictRule::kNoCloserThanAtStart
  // First the whole interval: the windows look only at these. Each
  // reachable neighbour with its limit: min_distance + its margin, or, by
  // the relaxed rule, no closer than it is at t0 when that is nearer.
  struct Reach {
    int k;
    double limit;
  };
  std::vector<Reach> reachable, near;
  reachable.reserve(neighbours.size());
  near.reserve(neighbours.size());
  {
    Vec3 lo, hi, nlo, nhi;
    hull_box(traj, t0 - kPad, t1 + kPad, lo, hi);
    const Vec3 x0 = traj.position(t0);
    for (std::size_t k = 0; k < neighbours.size(); ++k) {
      const Neighbour& nb = neighbours[k];
      if (nb.trajectory.empty()) continue;
      hull_box(nb.trajectory, t0 - kPad, t1 + kPad, nlo, nhi);
      const double reach = min_distance + nb.margin + 1e-9;  // (rounding of the evaluations)
      if (!(box_gap2(lo, hi, nlo, nhi) < reach * reach)) continue;
      double lim = min_distance + nb.margin;
      if (rule == ConflictRule::kNoCloserThanAtStart) {
        const double tn = std::clamp(t0, nb.trajectory.start_time(), nb.trajectory.end_time());
        lim = std::min(lim, (nb.trajectory.position(tn) - x0).norm() - kStartTolerance);
      }
      reachable.push_back(Reach{static_cast<int>(k), lim});
    }
  }
  if (reachable.empty()) return std::nullopt;
  long window = -1;
  auto enter = [&](double t) {
    const long w = static_cast<long>(std::floor((t - t0) / kWindow));
    if (w == window) return;
    window = w;
    const double wa = t0 + static_cast<double>(w) * kWindow - kPad, wb = wa + kWindow + 2.0 * kPad;
    Vec3 lo, hi, nlo, nhi;
    hull_box(traj, wa, wb, lo, hi);
    near.clear();
    for (const Reach& r : reachable) {
      const Neighbour& nb = neighbours[static_cast<std::size_t>(r.k)];
      hull_box(nb.trajectory, wa, wb, nlo, nhi);
      const double reach = min_distance + nb.margin + 1e-9;
      if (box_gap2(lo, hi, nlo, nhi) < reach * reach) near.push_back(r);
    }
  };
  auto check = [&](double t) -> std::optional<Conflict> {
    enter(t);
    if (near.empty()) return std::nullopt;
    const Vec3 x = traj.position(t);
    for (const Reach& r : near) {
      const Neighbour& nb = neighbours[static_cast<std::size_t>(r.k)];
      const double tn = std::clamp(t, nb.trajectory.start_time(), nb.trajectory.end_time());
      const double dd = (nb.trajectory.position(tn) - x).squaredNorm();
      if (r.limit > 0.0 && dd < r.limit * r.limit) return Conflict{t, nb.id, std::sqrt(dd)};
    }
    return std::nullopt;
  };
  for (double t = t0; t < t1; t += step)
    if (auto c = check(t)) return c;
  return check(t1);
}

std::vector<Vec3List> propose_detours(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal,
                                      const PlannerConfig::Topology& t, double z_lo, double z_hi) {
  std::vector<Vec3List> out;
  if (t.max_detours <= 0 || !start.allFinite() || !goal.allFinite()) return out;
  const Box3 b = map.bounds();
  auto blocked = [&](const Vec3& x) { return !b.contains(x) || x.z() < z_lo || x.z() > z_hi || map.is_occupied(x); };
  const Vec3 seg = goal - start;
  const double len = seg.norm();
  if (len < 1e-6) return out;
  const Vec3 d = seg / len;
  const double step = 0.5 * map.resolution();
  // The first blocked stretch [s_in, s_out] after the start's own free space.
  double s_in = -1.0, s_out = len;
  for (double s = 0.0; s <= len; s += step) {
    const bool bl = blocked(start + s * d);
    if (s_in < 0.0 && bl) s_in = s;
    else if (s_in >= 0.0 && !bl) {
      s_out = s;
      break;
    }
  }
  if (s_in < 0.0) return out;
  const Vec3 centre = start + 0.5 * (s_in + s_out) * d;
  // Sideways in the horizontal plane, then up and down.
  Vec3 lat = d.cross(Vec3::UnitZ());
  if (lat.norm() < 1e-6) lat = Vec3::UnitY();
  lat.normalize();
  Vec3List dirs = {lat, -lat};
  if (t.vertical) {
    Vec3 up = lat.cross(d).normalized();
    if (up.z() < 0.0) up = -up;
    dirs.push_back(up);
    dirs.push_back(-up);
  }
  struct Cand {
    double score;
    Vec3 w;
  };
  std::vector<Cand> cands;
  for (const Vec3& u : dirs) {
    // First free point beside the blocked middle, then the clearance on top.
    double free_at = -1.0;
    for (double r = step; r <= t.max_detour_distance; r += step)
      if (!blocked(centre + r * u)) {
        free_at = r;
        break;
      }
    if (free_at < 0.0) continue;
    double r = free_at;
    bool ok = true;
    for (double e = step; e <= t.detour_clearance + 1e-9; e += step)
      if (blocked(centre + (free_at + e) * u)) {
        ok = false;
        break;
      }
    if (ok) r = free_at + t.detour_clearance;
    else r = free_at + step;  // a gap narrower than the clearance: its first free cell
    if (r > t.max_detour_distance) continue;
    const Vec3 w = centre + r * u;
    if (blocked(w)) continue;
    // Promise: length of the two legs plus 4x what of them is blocked.
    double blocked_len = 0.0, total = 0.0;
    for (const auto& [a, c] : {std::pair<Vec3, Vec3>{start, w}, std::pair<Vec3, Vec3>{w, goal}}) {
      const double l = (c - a).norm();
      total += l;
      for (double s2 = 0.0; s2 < l; s2 += step)
        if (blocked(a + (s2 / l) * (c - a))) blocked_len += step;
    }
    cands.push_back({total + 4.0 * blocked_len, w});
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& c) { return a.score < c.score; });
  for (const Cand& cd : cands) {
    if (static_cast<int>(out.size()) >= t.max_detours) break;
    out.push_back(Vec3List{cd.w});
  }
  return out;
}

std::optional<Vec3> exit_point(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, double z_lo,
                               double z_hi) {
  const Box3 b = map.bounds();
  auto blocked = [&](const Vec3& x) { return !b.contains(x) || x.z() < z_lo || x.z() > z_hi || map.is_occupied(x); };
  if (!blocked(start)) return start;
  const double step = 0.5 * map.resolution();
  const double reach = map.inflation() + 1.0;
  const Vec3 to_goal = (goal - start).norm() > 1e-9 ? Vec3((goal - start).normalized()) : Vec3::UnitX();
  constexpr int kDirs = 24;
  std::optional<Vec3> best;
  double best_score = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kDirs + 2; ++k) {
    const Vec3 u = k < kDirs ? Vec3(std::cos(2.0 * M_PI * k / kDirs), std::sin(2.0 * M_PI * k / kDirs), 0.0)
                             : Vec3(0.0, 0.0, k == kDirs ? 1.0 : -1.0);
    for (double r = step; r <= reach; r += step) {
      const Vec3 x = start + r * u;
      if (map.raw_state(x) == map::CellState::kOccupied) break;  // through a real obstacle: no way out here
      if (blocked(x)) continue;
      // Out of the inflation at distance r, one more step of margin; toward the goal preferred.
      const Vec3 w = start + (r + 2.0 * step) * u;
      if (blocked(w)) break;
      const double score = r - 0.25 * step * u.dot(to_goal);
      if (score < best_score) {
        best_score = score;
        best = w;
      }
      break;
    }
  }
  return best;
}

spline::UniformBSpline braking_trajectory(const State& s, double t0, double max_acc) {
  if (!all_finite(s) || !std::isfinite(t0) || !(max_acc > 0.0) || !std::isfinite(max_acc)) return {};
  // x(tau) = x0 + v tau + a tau^2 / 2 until rest at T (a multiple of the
  // knot span), a = -v / T: at most max_acc on every axis. A uniform cubic
  // B-spline reproduces a quadratic exactly with Q_i = x(tau_i) - a dt^2 / 6
  // at tau_i = (i - 1) dt; after T every control point is the stop point
  // (position and velocity at t0 exact, rest at the end).
  constexpr double dt = 0.1;
  const double v_axis = s.velocity.cwiseAbs().maxCoeff();
  const int k = std::max(3, static_cast<int>(std::ceil(v_axis / max_acc / dt - 1e-9)));
  const double T = k * dt;
  const Vec3 a = -s.velocity / T;
  auto x = [&](double tau) { return Vec3(s.position + s.velocity * tau + 0.5 * a * tau * tau); };
  ControlPoints q(3, k + 5);
  for (int i = 0; i < k + 5; ++i) {
    const double tau = (i - 1) * dt;
    q.col(i) = tau <= T + 1e-12 ? Vec3(x(tau) - a * (dt * dt / 6.0)) : x(T);
  }
  return spline::UniformBSpline(q, 3, dt, t0);
}

double seen_stretch_end(const PlannerConfig& c, double t0, double v0, double v_max, double a_max) {
  if (!c.seen_stopping_prefix) return -std::numeric_limits<double>::infinity();
  const double v = v0 < c.seen_prefix_rest_speed ? v0 : v_max;
  return t0 + c.seen_prefix_reaction + v / a_max;
}

double raw_clearance(const map::OccupancyMap& map, const Vec3& x, double r) {
  if (!(r > 0.0)) return 0.0;
  const double res = map.resolution();
  const int k = static_cast<int>(std::ceil(r / res - 1e-9));
  double best2 = r * r;
  for (int i = -k; i <= k; ++i)
    for (int j = -k; j <= k; ++j)
      for (int l = -k; l <= k; ++l) {
        const Vec3 d(i * res, j * res, l * res);
        const double d2 = d.squaredNorm();
        if (d2 >= best2) continue;
        if (map.raw_state(x + d) == map::CellState::kOccupied) best2 = d2;
      }
  return std::sqrt(best2);
}

spline::UniformBSpline stop_along(const spline::UniformBSpline& tr, double t0, double max_acc) {
  if (tr.empty() || !std::isfinite(t0) || !(max_acc > 0.0) || !std::isfinite(max_acc)) return {};
  if (t0 < tr.start_time() || t0 > tr.end_time()) return {};
  auto at = [&](double t) { return std::min(t, tr.end_time()); };
  // Warp phi with phi'(tau) = 1 - 3x^2 + 2x^3, x = tau / T: the path speed
  // falls smoothly from its value to 0 (phi'' = 0 at both ends, so the
  // start keeps the trajectory's acceleration and the stop is gentle), the
  // peak along-path deceleration is 1.5 |x'| / T, and phi(T) = T / 2. T
  // holds that peak at max_acc / 1.1 for the fastest axis over the stretch
  // still flown; the curvature term |x''| phi'^2 stays within what the
  // trajectory itself needed.
  auto phi = [](double tau, double T) {
    const double x = std::min(tau / T, 1.0);
    return T * (x - x * x * x + 0.5 * x * x * x * x);
  };
  const double v0 = tr.velocity(t0).cwiseAbs().maxCoeff();
  double T = std::max(0.3, 1.65 * v0 / max_acc);
  for (int it = 0; it < 2; ++it) {
    double v = v0;
    for (double u = t0; u <= t0 + 0.5 * T + 1e-9; u += 0.05) v = std::max(v, tr.velocity(at(u)).cwiseAbs().maxCoeff());
    T = std::max(0.3, 1.65 * v / max_acc);
  }
  constexpr double dt = 0.1;
  const int k_stop = static_cast<int>(std::ceil(T / dt - 1e-9));
  T = k_stop * dt;
  Vec3List w;
  for (int k = 0; k <= k_stop + 3; ++k) w.push_back(tr.position(at(t0 + phi(k * dt, T))));
  spline::FitConfig fc;
  fc.degree = 3;
  fc.knot_span = dt;
  fc.start_time = t0;
  fc.start_velocity = tr.velocity(t0);
  fc.start_acceleration = tr.acceleration(t0);
  fc.end_velocity = Vec3::Zero();
  fc.end_acceleration = Vec3::Zero();
  fc.boundary_weight = 10.0;
  try {
    return spline::fit_waypoints(w, fc);
  } catch (const Error&) {
    return {};
  }
}

std::optional<spline::UniformBSpline> choose_stop(const State& s, const spline::UniformBSpline* trajectory,
                                                  const map::OccupancyMap& map, double t0, double max_acc) {
  constexpr double kStopCreepSpeed = 0.3;  // [m/s]
  spline::UniformBSpline b = braking_trajectory(s, t0, max_acc);
  spline::UniformBSpline p;
  if (trajectory && !trajectory->empty() && t0 >= trajectory->start_time() && t0 <= trajectory->end_time() &&
      (trajectory->position(t0) - s.position).norm() < 0.05)
    p = stop_along(*trajectory, t0, max_acc);
  auto hit = [&](const spline::UniformBSpline& x) {
    const auto c = first_collision(x, map, t0, x.end_time(), 0.05);
    return c ? *c : std::numeric_limits<double>::infinity();
  };
  const double inf = std::numeric_limits<double>::infinity();
  const double hb = b.empty() ? -inf : hit(b);
  if (!p.empty()) {
    const double hp = hit(p);
    // Faster within the first 0.1 s than now, and than a creep: near rest
    // a stop along the path (its shortest, 0.3 s) drifts along it at a few
    // cm/s, which lets a drone stopped on the inflation's edge drift out
    // along its exit path (AgentStall.ADroneTheMapClosedInAroundFliesOut...).
    const bool speeds_up = p.velocity(std::min(t0 + 0.1, p.end_time())).norm() >
                           std::max(s.velocity.norm(), kStopCreepSpeed) + 0.02;
    const bool brake_free = hb == inf;
    if (hp >= hb && !(speeds_up && brake_free)) return p;
  }
  if (b.empty()) return std::nullopt;
  return b;
}

using Clock = std::chrono::steady_clock;

namespace {

/// Samples a uniform B-spline S times per segment, at local x = (a + o) / S
/// (a = 0..S-1, offset o in [0, 1)), through a table of basis weights: a
/// sample costs p + 1 multiply-adds of control points instead of a de Boor
/// evaluation. The table is rebuilt only when (p, S, o) change.
class CurveSampler {
 public:
  void set(int p, int S, double offset) {
    if (p == p_ && S == S_ && offset == o_) return;
    p_ = p;
    S_ = S;
    o_ = offset;
    w_.resize(static_cast<std::size_t>(S) * (p + 1));
    for (int a = 0; a < S; ++a) spline::UniformBSpline::basis(p, (a + offset) / S, 0, 1.0, &w_[a * (p + 1)]);
  }
  int samples() const { return S_; }
  double x(int a) const { return (a + o_) / S_; }
  /// Position of sample a on segment k of the control points q.
  Vec3 at(const ControlPoints& q, int k, int a) const {
    const double* w = &w_[static_cast<std::size_t>(a) * (p_ + 1)];
    Vec3 x = w[0] * q.col(k);
    for (int j = 1; j <= p_; ++j) x += w[j] * q.col(k + j);
    return x;
  }

 private:
  int p_ = -1, S_ = 0;
  double o_ = -1.0;
  std::vector<double> w_;
};

}  // namespace


struct LocalPlanner::Impl {
  explicit Impl(const PlannerConfig& c)
      : smooth(3), feas(FeasibilityLimits{c.max_vel, c.max_acc, c.max_jerk}), obs(c.obstacle_clearance),
        optimizer(c.solver), astar(c.astar) {
    // The rebound loop asks for the same way round the same obstacle many
    // times in one plan (measured: 65 % of the searches of failing forest
    // replans repeat an earlier one's start and goal cells).
    astar.set_memo(true);
  }
  SmoothnessCost smooth;
  FeasibilityCost feas;
  ObstacleCost obs;
  ReciprocalCost recip;
  TerminalCost terminal;
  AltitudeCost altitude;
  bool reserved = false;  // A* buffers sized for this planner's boxes
  CurveSampler mark_sampler, check_sampler;
  std::vector<double> scratch;  // tridiagonal solve
  Optimizer optimizer;
  AStar astar;
  std::vector<WeightedTerm> terms;
  Vec3List polyline, waypoints, path;
  Vec3List goal_path;               // A* path to the local goal (the A* guess, the creep)
  std::vector<double> cum;          // arc length along the polyline
  std::vector<double> prof_s, prof_t;  // velocity profile table
  std::vector<char> marked;
  ControlPoints q;
};

LocalPlanner::LocalPlanner(const PlannerConfig& config) {
  config.validate();
  config_ = config;
  impl_ = std::make_unique<Impl>(config_);
}
LocalPlanner::~LocalPlanner() = default;
LocalPlanner::LocalPlanner(LocalPlanner&&) noexcept = default;
LocalPlanner& LocalPlanner::operator=(LocalPlanner&&) noexcept = default;

void LocalPlanner::set_config(const PlannerConfig& config) {
  config.validate();
  config_ = config;
  impl_ = std::make_unique<Impl>(config_);
}

void altitude_band(const map::OccupancyMap& map, const PlannerConfig& c, double& z_lo, double& z_hi) {
  const Box3 b = map.bounds();
  z_lo = b.min().z();
  z_hi = b.max().z();
  if (c.min_altitude) z_lo = std::max(z_lo, *c.min_altitude);
  if (c.max_altitude) z_hi = std::min(z_hi, *c.max_altitude);
  const double infl = map.inflation();
  if (z_hi - z_lo > 2.0 * infl + 2.0 * map.resolution()) {
    z_lo += infl;
    z_hi -= infl;
  }
}

namespace {

/// Cubic B-spline through waypoints W_0..W_K at the knots t_0 + k dt with
/// velocities v0 at the first and v1 at the last: K + 3 control points from
/// the tridiagonal system (Q_k + 4 Q_{k+1} + Q_{k+2}) / 6 = W_k after
/// eliminating Q_0 = Q_2 - 2 dt v0 and Q_{K+2} = Q_K + 2 dt v1 (Thomas
/// algorithm; O(K), no allocation once `scratch` has grown).
void interpolate_cubic(const Vec3List& W, double dt, const Vec3& v0, const Vec3& v1, ControlPoints& q,
                       std::vector<double>& scratch) {
  const int K = static_cast<int>(W.size()) - 1;  // >= 1
  const int m = K + 1;                           // unknowns Q_1 .. Q_{K+1}
  q.resize(3, K + 3);
  scratch.resize(static_cast<std::size_t>(m));
  double* c = scratch.data();  // modified super-diagonal
  // Row 0: 4 Q_1 + 2 Q_2 = 6 W_0 + 2 dt v0; rows 1..K-1: Q_k + 4 Q_{k+1} + Q_{k+2} = 6 W_k;
  // row K: 2 Q_K + 4 Q_{K+1} = 6 W_K - 2 dt v1. Forward sweep into q's columns 1..K+1.
  for (int r = 0; r < m; ++r) {
    const double a = r == 0 ? 0.0 : (r == K ? 2.0 : 1.0);  // sub-diagonal
    const double b = 4.0;
    const double sup = r == 0 ? 2.0 : 1.0;  // super-diagonal (unused on the last row)
    Vec3 d = 6.0 * W[static_cast<std::size_t>(r)];
    if (r == 0) d += 2.0 * dt * v0;
    if (r == K) d -= 2.0 * dt * v1;
    const double den = b - (r > 0 ? a * c[r - 1] : 0.0);
    c[r] = sup / den;
    if (r > 0) d -= a * q.col(r);  // q.col(r) holds d'_{r-1}
    q.col(r + 1) = d / den;
  }
  for (int r = m - 2; r >= 0; --r) q.col(r + 1) -= c[r] * q.col(r + 2);
  q.col(0) = q.col(2) - 2.0 * dt * v0;
  q.col(K + 2) = q.col(K) + 2.0 * dt * v1;
}

/// Overwrite the first p control points so that derivatives 0..p-1 at t_0
/// match the start state (orders 0..2) and the current spline (orders >= 3).
void pin_start_state(ControlPoints& q, int p, double dt, const State& st) {
  if (p == 3) {
    // Closed form: (Q0 + 4 Q1 + Q2) / 6 = x, (Q2 - Q0) / (2 dt) = v, (Q0 - 2 Q1 + Q2) / dt^2 = a.
    const double dt2 = dt * dt;
    const Vec3 q1 = st.position - st.acceleration * (dt2 / 6.0);
    const Vec3 sum = 2.0 * st.position + st.acceleration * (2.0 * dt2 / 3.0);
    const Vec3 diff = 2.0 * dt * st.velocity;
    q.col(0) = 0.5 * (sum - diff);
    q.col(1) = q1;
    q.col(2) = 0.5 * (sum + diff);
    return;
  }
  double w[spline::kMaxDegree + 1];
  Eigen::MatrixXd A(p, p);
  Eigen::MatrixXd b(p, 3);
  for (int r = 0; r < p; ++r) {
    spline::UniformBSpline::basis(p, 0.0, r, dt, w);
    for (int j = 0; j < p; ++j) A(r, j) = w[j];
    Vec3 target;
    if (r == 0) target = st.position;
    else if (r == 1) target = st.velocity;
    else if (r == 2) target = st.acceleration;
    else {
      target = Vec3::Zero();
      for (int j = 0; j <= p; ++j) target += w[j] * q.col(j);
    }
    // Remove the contribution of Q_p (zero for r < p, kept for safety).
    target -= w[p] * q.col(p);
    b.row(r) = target.transpose();
  }
  const Eigen::MatrixXd x = A.fullPivLu().solve(b);
  for (int j = 0; j < p; ++j) q.col(j) = x.row(j).transpose();
}

/// Largest ratio of control-point |v| / v_max and sqrt(|a| / a_max) per axis
/// over the derivative control points that involve a free point.
double limit_ratio(const ControlPoints& q, int p, double dt, int first_free, double vmax, double amax) {
  const int n = static_cast<int>(q.cols());
  double r = 0.0;
  for (int i = std::max(0, first_free - 1); i + 1 < n; ++i)
    r = std::max(r, ((q.col(i + 1) - q.col(i)) / dt).cwiseAbs().maxCoeff() / vmax);
  if (p >= 2)
    for (int i = std::max(0, first_free - 2); i + 2 < n; ++i)
      r = std::max(r, std::sqrt(((q.col(i + 2) - 2.0 * q.col(i + 1) + q.col(i)) / (dt * dt)).cwiseAbs().maxCoeff() /
                                amax));
  return r;
}

}  // namespace

namespace {

/// Where a plan may not go: outside the map, outside the altitude band
/// (altitude_band), or occupied on the inflated map.
struct PlanSpace {
  PlanSpace(const map::OccupancyMap& m, const PlannerConfig& c) : map(m), bounds(m.bounds()) {
    altitude_band(m, c, z_lo, z_hi);
  }
  bool blocked(const Vec3& x) const {
    return !bounds.contains(x) || x.z() < z_lo || x.z() > z_hi || map.is_occupied(x);
  }
  const map::OccupancyMap& map;
  Box3 bounds;
  double z_lo = 0.0, z_hi = 0.0;
};

/// Ranks finished results: safe before approximate before failed; then
/// the lower weighted cost.
bool better(const PlanResult& a, const PlanResult& b) {
  auto rank = [](const PlanResult& r) {
    return r.status == PlanStatus::kSafe ? 0 : r.status == PlanStatus::kApproximate ? 1 : 2;
  };
  if (rank(a) != rank(b)) return rank(a) < rank(b);
  return a.total_cost < b.total_cost;
}

/// Worth another topology: a failure the geometry may explain, or a usable
/// plan that is not collision-free over its whole length.
bool try_another(const PlanResult& r) {
  if (r.status == PlanStatus::kSafe) return false;
  switch (r.reason) {
    case PlanFailure::kCollision:
    case PlanFailure::kNoPath:
    case PlanFailure::kLimitsExceeded:
    case PlanFailure::kOptimizerFailed:
    case PlanFailure::kDroneConflict:
    case PlanFailure::kTimeBudget: return true;
    default: return false;
  }
}

}  // namespace

void LocalPlanner::reserve(const map::OccupancyMap& map) {
  // The largest box a horizon-long search can need on this map.
  const double side = config_.planning_horizon + 2.0 * config_.astar.margin;
  const double zext = std::min(side, map.bounds().sizes().z());
  const double r = config_.astar.resolution;
  // (+2 cells per axis: a box's edges need not fall on cell boundaries)
  const double nxy = std::ceil(side / r) + 2.0, nz = std::ceil(zext / r) + 2.0;
  impl_->astar.reserve(static_cast<std::int64_t>(nxy * nxy * nz));
  impl_->reserved = true;
}

PlanResult LocalPlanner::plan(const PlanRequest& req) {
  const auto wall0 = Clock::now();
  if (!impl_->reserved && req.map) reserve(*req.map);
  impl_->astar.clear_memo();  // the map may have changed since the last plan
  // The budget starts after the one-off sizing.
  const double budget_ms = req.time_budget_ms > 0.0 ? req.time_budget_ms : config_.time_budget_ms;
  // Both budgets read one meter (kWork): the optimized guesses' work counts
  // toward the whole plan's budget too.
  WorkMeter meter;
  const bool by_work = config_.budget_clock == BudgetClock::kWork;
  const CpuBudget budget(budget_ms, &meter, by_work);
  // The optimized guesses get the budget less the creep's reserve.
  const bool creep_on = config_.creep.enabled && config_.degree == 3 && req.attempt >= config_.creep.min_attempt;
  const CpuBudget opt_budget(creep_on ? (1.0 - config_.creep.budget_share) * budget_ms : budget_ms, &meter, by_work);
  auto out_of_time = [&] { return opt_budget.expired(); };
  auto wall_ms = [](Clock::time_point a) {
    return std::chrono::duration<double, std::milli>(Clock::now() - a).count();
  };
  PlanResult best = plan_once(req, opt_budget);
  best.guesses = 1;
  best.guess = 0;
  PlanResult sum;  // accumulates the work of every attempt
  auto account = [&](const PlanResult& r) {
    sum.iterations += r.iterations;
    sum.evaluations += r.evaluations;
    sum.solves += r.solves;
    sum.front_end_ms += r.front_end_ms;
    sum.guess_ms += r.guess_ms;
    sum.solve_ms += r.solve_ms;
    sum.check_ms += r.check_ms;
    sum.rebounds += r.rebounds;
    sum.weight_raises += r.weight_raises;
    sum.budget_exhausted = sum.budget_exhausted || r.budget_exhausted;
  };
  account(best);
  int guesses = 1;
  if (config_.topology.enabled && try_another(best) && best.reason != PlanFailure::kTimeBudget && !out_of_time()) {
    // Other topologies: detours past the first obstacle on the straight line
    // to the local goal (the one the first guess used after horizon clipping).
    double z_lo, z_hi;
    altitude_band(*req.map, config_, z_lo, z_hi);
    const auto g0 = Clock::now();
    std::vector<Vec3List> guides;
    if (best.reason != PlanFailure::kInvalidRequest && best.local_goal.allFinite() &&
        (best.local_goal - req.start.position).norm() > 1e-6) {
      guides = propose_detours(*req.map, req.start.position, best.local_goal, config_.topology, z_lo, z_hi);
      // A start inside the inflation: first the way out, to the nearest free point.
      if (best.started_blocked)
        if (auto e = exit_point(*req.map, req.start.position, best.local_goal, z_lo, z_hi))
          guides.insert(guides.begin(), Vec3List{*e});
      // The straight line itself is another guess when the first one
      // followed the previous trajectory or given via points.
      if (req.previous || !req.via_points.empty()) guides.insert(guides.begin(), Vec3List{});
    }
    sum.guess_ms += wall_ms(g0);
    // A retry starts at another topology (rotation by the attempt number).
    const std::size_t k0 = guides.empty() ? 0 : static_cast<std::size_t>(std::max(0, req.attempt)) % guides.size();
    for (std::size_t a = 0; a < guides.size() && !out_of_time(); ++a) {
      PlanRequest again = req;
      again.previous = nullptr;
      again.local_goal = best.local_goal;
      again.via_points = guides[(k0 + a) % guides.size()];
      PlanResult r = plan_once(again, opt_budget);
      ++guesses;
      account(r);
      r.guess = static_cast<int>((k0 + a) % guides.size()) + 1;
      const bool done = r.status == PlanStatus::kSafe;
      if (better(r, best)) best = std::move(r);
      if (done) break;
    }
  }
  // The A* path to the local goal (the retry's guess and the creep's path)
  // stays inside the altitude band the plans keep (and holds the start).
  bool path_ready = false;
  auto search_local_goal = [&](const CpuBudget& within) -> bool {
    Impl& m = *impl_;
    const auto f0 = Clock::now();
    double z_lo, z_hi;
    altitude_band(*req.map, config_, z_lo, z_hi);
    const double cell = config_.astar.resolution;
    m.astar.set_altitude_band(std::min(z_lo, req.start.position.z() - cell), std::max(z_hi, req.start.position.z() + cell));
    m.astar.set_budget(&within);
    const AStarStatus st = m.astar.search(*req.map, req.start.position, best.local_goal, m.goal_path);
    m.astar.set_altitude_band(-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
    sum.check_ms += wall_ms(f0);
    path_ready = st == AStarStatus::kFound && m.goal_path.size() >= 2;
    return path_ready;
  };
  if (config_.retry_with_astar_guess && best.status == PlanStatus::kFailed &&
      (best.reason == PlanFailure::kCollision || best.reason == PlanFailure::kNoPath) && !out_of_time()) {
    // Last topology: the initial guess along an A* path to the local goal.
    Impl& m = *impl_;
    if (search_local_goal(opt_budget)) {
      PlanRequest again = req;
      again.previous = nullptr;
      again.local_goal = best.local_goal;
      again.via_points.clear();
      // Thin the cell path to points about d_cp apart (keeps the guess smooth).
      double acc = 0.0;
      for (std::size_t i = 1; i + 1 < m.goal_path.size(); ++i) {
        acc += (m.goal_path[i] - m.goal_path[i - 1]).norm();
        if (acc >= config_.control_point_spacing) {
          again.via_points.push_back(m.goal_path[i]);
          acc = 0.0;
        }
      }
      PlanResult r = plan_once(again, opt_budget);
      ++guesses;
      account(r);
      r.guess = -1;
      r.retried = true;
      if (better(r, best)) best = std::move(r);
      else best.retried = true;
    }
  }
  if (creep_on && best.status == PlanStatus::kFailed && try_another(best) &&
      best.reason != PlanFailure::kInvalidRequest && best.local_goal.allFinite() && !budget.expired() &&
      (path_ready || search_local_goal(budget))) {
    // Last resort: creep along the A* path (PlannerConfig::Creep).
    const auto c0 = Clock::now();
    PlanResult r = creep(req, best.local_goal);
    sum.check_ms += wall_ms(c0);
    if (r.status == PlanStatus::kSafe) best = std::move(r);
  }
  best.guesses = guesses;
  best.iterations = sum.iterations;
  best.evaluations = sum.evaluations;
  best.solves = sum.solves;
  best.rebounds = sum.rebounds;
  best.weight_raises = sum.weight_raises;
  best.front_end_ms = sum.front_end_ms;
  best.guess_ms = sum.guess_ms;
  best.solve_ms = sum.solve_ms;
  best.check_ms = sum.check_ms;
  best.budget_exhausted = sum.budget_exhausted || out_of_time() || budget.expired();
  if (best.status == PlanStatus::kFailed && best.budget_exhausted && best.reason != PlanFailure::kInvalidRequest &&
      best.reason != PlanFailure::kStartInObstacle && best.reason != PlanFailure::kGoalOutsideMap) {
    best.detail = "time budget of " + std::to_string(budget.budget_ms()) + " ms spent after " +
                  std::to_string(guesses) + " guess(es); best: " + to_string(best.reason) +
                  (best.detail.empty() ? "" : ": " + best.detail);
    best.reason = PlanFailure::kTimeBudget;
  }
  best.cpu_ms = budget.elapsed_cpu_ms();
  best.work_ms = meter.units() / 1000.0;
  impl_->optimizer.set_budget(nullptr);  // the budget dies with this call
  impl_->astar.set_budget(nullptr);
  impl_->astar.set_edge_leave(0.0);
  best.compute_ms = std::chrono::duration<double, std::milli>(Clock::now() - wall0).count();
  return best;
}

PlanResult LocalPlanner::creep(const PlanRequest& req, const Vec3& goal) {
  PlanResult res;
  res.status = PlanStatus::kFailed;
  res.reason = PlanFailure::kNoPath;
  res.local_goal = goal;
  res.guess = -2;
  Impl& m = *impl_;
  const PlannerConfig& c = config_;
  const map::OccupancyMap& map = *req.map;
  const PlanSpace space(map, c);
  auto blocked = [&](const Vec3& x) { return space.blocked(x); };
  const Vec3List& path = m.goal_path;
  if (path.size() < 2) return res;
  // Control points: the start state's three, then the path every h of arc
  // length up to creep.length, then the end twice more (rest there).
  const double h = std::min(c.astar.resolution, map.resolution());
  Vec3List& w = m.waypoints;
  w.clear();
  double along = 0.0, next = h;
  for (std::size_t k = 1; k < path.size() && along < c.creep.length; ++k) {
    const Vec3 a = path[k - 1], d = path[k] - path[k - 1];
    const double l = d.norm();
    while (l > 1e-12 && next <= along + l && next <= c.creep.length) {
      w.push_back(a + ((next - along) / l) * d);
      next += h;
    }
    along += l;
  }
  if (along <= c.creep.length) w.push_back(path.back());
  if (w.empty()) return res;
  const int n = static_cast<int>(w.size()) + 5;
  m.q.resize(3, n);
  for (int i = 0; i < static_cast<int>(w.size()); ++i) m.q.col(i + 3) = w[static_cast<std::size_t>(i)];
  m.q.col(n - 2) = w.back();
  m.q.col(n - 1) = w.back();
  const double vmax = req.max_vel > 0.0 ? req.max_vel : c.max_vel;
  double dt = h / std::min(c.creep.speed, vmax);
  double ratio = 0.0;
  for (int it = 0; it < 4; ++it) {
    pin_start_state(m.q, 3, dt, req.start);
    ratio = limit_ratio(m.q, 3, dt, 3, vmax, c.max_acc);
    if (ratio <= 1.0) break;
    dt *= ratio * 1.01;
  }
  res.trajectory = spline::UniformBSpline(m.q, 3, dt, req.start_time);
  res.knot_span = dt;
  res.local_goal = w.back();
  res.crept = true;
  res.started_blocked = blocked(req.start.position);
  if (ratio > 1.0 + c.reallocation_tolerance) {
    res.reason = PlanFailure::kLimitsExceeded;
    res.detail = "creep: control points exceed v_max / a_max by factor " + std::to_string(ratio);
    return res;
  }
  // The final check, as every plan's: free from where it first leaves the
  // start's inflation (within one inflation and two cells of arc length,
  // never deeper toward the sensed obstacle than the start), to its end.
  const double check = c.check_step > 0.0 ? c.check_step : 0.5 * map.resolution();
  const double deep_r = std::max(0.0, map.inflation() - map.resolution());
  const double start_clear = res.started_blocked ? raw_clearance(map, req.start.position, deep_r) : deep_r;
  const double leave_within = edge_leave_distance(map);
  const int segs = n - 3;
  const int S = std::max(2, static_cast<int>(std::ceil(2.0 * h / check)));
  bool inside = res.started_blocked;
  Vec3 last = req.start.position;
  double arc = 0.0;
  for (int k = 0; k < segs; ++k)
    for (int a = 0; a <= S; ++a) {
      if (a == S && k + 1 < segs) continue;  // the next segment's first sample
      const double t = req.start_time + (k + static_cast<double>(a) / S) * dt;
      const Vec3 x = res.trajectory.position(t);
      arc += (x - last).norm();
      last = x;
      if (!blocked(x)) {
        inside = false;
        continue;
      }
      const bool leaving = inside && arc <= leave_within &&
                           raw_clearance(map, x, deep_r) >= std::min(deep_r, start_clear) - 0.5 * map.resolution();
      if (leaving) continue;
      res.reason = PlanFailure::kCollision;
      res.collision_time = t;
      res.detail = "creep: final check: collision at t = " + std::to_string(t) + " s";
      return res;
    }
  const double dur = res.trajectory.duration();
  if (req.neighbours && !req.neighbours->empty()) {
    const double t1 = req.start_time + c.swarm_check_fraction * dur;
    if (const auto cf = first_conflict(res.trajectory, *req.neighbours, req.start_time, t1, 0.05, c.conflict_distance,
                                       ConflictRule::kNoCloserThanAtStart)) {
      res.reason = PlanFailure::kDroneConflict;
      res.detail = "creep: final check: " + std::to_string(cf->distance) + " m from drone " +
                   std::to_string(cf->neighbour) + " at t = " + std::to_string(cf->time) + " s";
      return res;
    }
  }
  res.status = PlanStatus::kSafe;
  res.reason = PlanFailure::kNone;
  res.detail = "creep along the A* path";
  return res;
}

PlanResult LocalPlanner::plan_once(const PlanRequest& req, const CpuBudget& budget) {
  const auto t_start = Clock::now();
  auto mark_t = t_start;
  // Time split (steady clock: no system call): charge the time since the
  // last mark to one bucket.
  auto charge = [&](double& bucket) {
    const auto now = Clock::now();
    bucket += std::chrono::duration<double, std::milli>(now - mark_t).count();
    mark_t = now;
  };
  auto out_of_time = [&] { return budget.expired(); };
  PlanResult res;
  Impl& m = *impl_;
  const PlannerConfig& c = config_;
  auto elapsed_ms = [&] { return std::chrono::duration<double, std::milli>(Clock::now() - t_start).count(); };
  auto fail = [&](PlanFailure why, std::string detail) -> PlanResult {
    res.status = PlanStatus::kFailed;
    res.reason = why;
    res.detail = std::move(detail);
    res.compute_ms = elapsed_ms();
    return res;
  };
  m.optimizer.set_budget(&budget);
  m.astar.set_budget(&budget);
  try {
    // ---------------- request validation (status, never throws) ----------
    if (!req.map) return fail(PlanFailure::kInvalidRequest, "PlanRequest.map: required");
    if (!std::isfinite(req.start_time)) return fail(PlanFailure::kInvalidRequest, "PlanRequest.start_time: not finite");
    if (!all_finite(req.start)) return fail(PlanFailure::kInvalidRequest, "PlanRequest.start: not finite");
    if (!req.local_goal.allFinite()) return fail(PlanFailure::kInvalidRequest, "PlanRequest.local_goal: not finite");
    if (!req.goal_velocity.allFinite())
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.goal_velocity: not finite");
    if (!finite_nonneg(req.max_vel))
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.max_vel: must be finite and >= 0 (0 = config)");
    if (!finite_nonneg(req.time_budget_ms))
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.time_budget_ms: must be finite and >= 0 (0 = config)");
    if (!finite_nonneg(req.knot_span))
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.knot_span: must be finite and >= 0 (0 = auto)");
    for (std::size_t i = 0; i < req.via_points.size(); ++i)
      if (!req.via_points[i].allFinite())
        return fail(PlanFailure::kInvalidRequest, "PlanRequest.via_points[" + std::to_string(i) + "]: not finite");
    for (std::size_t i = 0; i < req.extra_terms.size(); ++i)
      if (!req.extra_terms[i].term || !finite_nonneg(req.extra_terms[i].weight))
        return fail(PlanFailure::kInvalidRequest,
                    "PlanRequest.extra_terms[" + std::to_string(i) + "]: null term or invalid weight");
    const map::OccupancyMap& map = *req.map;
    const Box3 bounds = map.bounds();
    // Planning treats positions outside the map (or the altitude range) as
    // obstacles: the drone must not leave the mapped volume.
    const PlanSpace space(map, c);
    const double z_lo = space.z_lo, z_hi = space.z_hi;
    auto blocked = [&](const Vec3& x) { return space.blocked(x); };
    if (!bounds.contains(req.start.position))
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.start.position: outside the map bounds");
    if (map.raw_state(req.start.position) == map::CellState::kOccupied)
      return fail(PlanFailure::kStartInObstacle, "start position is occupied on the map (not only inflated)");
    if (!map.contains(req.local_goal)) return fail(PlanFailure::kGoalOutsideMap, "local goal outside map bounds");
    // A start inside the inflation (or the floor / ceiling margin) is
    // allowed: the trajectory must leave it and be free from then on (the
    // checks skip the first blocked stretch, nothing after it).
    const bool start_blocked = blocked(req.start.position);
    res.started_blocked = start_blocked;
    // A free start on the inflation's edge, with leave to cross it
    // (PlanRequest::leave_edge): its clearance to sensed cells bounds how
    // deep the curve may go on its way out.
    const double edge_r = map.inflation() + map.resolution();
    const double edge_clear =
        req.leave_edge && !start_blocked ? raw_clearance(map, req.start.position, edge_r) : edge_r;
    const bool on_edge = req.leave_edge && !start_blocked && edge_clear < edge_r;
    res.left_edge = on_edge;
    m.astar.set_edge_leave(on_edge ? edge_leave_distance(map) : 0.0);
    // A goal beyond the floor or the ceiling: the nearest reachable altitude.
    Vec3 goal = req.local_goal;
    goal.z() = std::clamp(goal.z(), z_lo, z_hi);

    const int p = c.degree;
    const double vmax = req.max_vel > 0.0 ? req.max_vel : c.max_vel;
    const double amax = c.max_acc;
    double dt = req.knot_span > 0.0 ? req.knot_span : 1.5 * c.control_point_spacing / vmax;
    const double res_map = map.resolution();
    const double check_dist = c.check_step > 0.0 ? c.check_step : 0.5 * res_map;

    // ---------------- local goal on the guide polyline -------------------
    m.polyline.clear();
    m.polyline.push_back(req.start.position);
    for (const Vec3& v : req.via_points) m.polyline.push_back(v);
    if (req.via_points.empty() && req.previous && !req.previous->empty() &&
        req.previous->start_time() <= req.start_time && req.previous->end_time() > req.start_time) {
      // Follow the previous trajectory, but only while it does not lead away
      // from the goal (distance to the goal must decrease).
      double last_d = (goal - req.start.position).norm();
      for (double t = req.start_time + dt; t < req.previous->end_time(); t += dt) {
        const Vec3 x = req.previous->position(t);
        const double d = (goal - x).norm();
        if (!x.allFinite() || d >= last_d) break;
        last_d = d;
        m.polyline.push_back(x);
      }
    }
    m.polyline.push_back(goal);
    m.cum.assign(1, 0.0);
    for (std::size_t i = 1; i < m.polyline.size(); ++i)
      m.cum.push_back(m.cum.back() + (m.polyline[i] - m.polyline[i - 1]).norm());
    auto point_at = [&](double s) -> Vec3 {
      s = std::clamp(s, 0.0, m.cum.back());
      std::size_t i = 1;
      while (i + 1 < m.cum.size() && m.cum[i] < s) ++i;
      const double len = m.cum[i] - m.cum[i - 1];
      const double a = len > 1e-12 ? (s - m.cum[i - 1]) / len : 1.0;
      return m.polyline[i - 1] + a * (m.polyline[i] - m.polyline[i - 1]);
    };
    double L = m.cum.back();
    const bool clipped = L > c.planning_horizon;
    if (clipped) L = c.planning_horizon;
    Vec3 target = point_at(L);
    if (blocked(target)) {
      // Step back along the guide until free.
      double s = L;
      while (s > 0.0 && blocked(point_at(s))) s -= 0.5 * res_map;
      if (s <= 0.0 || !clipped) return fail(PlanFailure::kGoalInObstacle, "local goal occupied and no free point before it");
      L = s;
      target = point_at(L);
    }
    res.local_goal = target;
    const Vec3 dir_end = L > 1e-9 ? Vec3((point_at(L) - point_at(std::max(0.0, L - 0.05))).normalized()) : Vec3::Zero();
    const Vec3 end_vel = clipped ? Vec3(vmax * dir_end) : req.goal_velocity;

    // ---------------- initial guess: profile along the polyline ----------
    const double a_plan = 0.5 * amax;
    const double v0 = std::clamp(L > 1e-9 ? req.start.velocity.dot((point_at(std::min(L, 0.05)) - req.start.position).normalized()) : 0.0,
                                 0.0, vmax);
    const double v_end = std::min(vmax, end_vel.norm());
    const double ds = std::max(0.05, L / 150.0);
    m.prof_s.assign(1, 0.0);
    m.prof_t.assign(1, 0.0);
    for (double s = 0.0; s < L - 1e-12;) {
      const double s1 = std::min(L, s + ds), mid = 0.5 * (s + s1);
      const double v = std::max(0.05, std::min({vmax, std::sqrt(v0 * v0 + 2 * a_plan * mid),
                                                std::sqrt(v_end * v_end + 2 * a_plan * (L - mid))}));
      m.prof_t.push_back(m.prof_t.back() + (s1 - s) / v);
      m.prof_s.push_back(s1);
      s = s1;
    }
    const double T = m.prof_t.back();
    // A limit far beyond what a_max reaches within the horizon makes the
    // knot span tiny and the curve thousands of segments long, every one of
    // them checked: refused at once instead of run for seconds.
    constexpr double kMaxSegments = 2000;
    if (!(T / dt <= kMaxSegments))
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.max_vel: " + std::to_string(vmax) +
                                                    " m/s needs more than 2000 knot spans of " + std::to_string(dt) +
                                                    " s for the local goal");
    const int K = std::max(p + 1, static_cast<int>(std::ceil(T / dt)));
    const double tscale = T > 0.0 ? T / (K * dt) : 0.0;  // waypoint k at profile time k dt tscale
    m.waypoints.clear();
    std::size_t j = 0;
    for (int k = 0; k <= K; ++k) {
      const double tk = k * dt * tscale;
      while (j + 1 < m.prof_t.size() && m.prof_t[j + 1] < tk) ++j;
      double s = m.prof_s[j];
      if (j + 1 < m.prof_t.size()) {
        const double a = (tk - m.prof_t[j]) / std::max(1e-12, m.prof_t[j + 1] - m.prof_t[j]);
        s = m.prof_s[j] + std::clamp(a, 0.0, 1.0) * (m.prof_s[j + 1] - m.prof_s[j]);
      }
      m.waypoints.push_back(point_at(s));
    }
    spline::FitConfig fc;
    fc.degree = p;
    fc.knot_span = dt;
    fc.start_time = req.start_time;
    fc.start_velocity = req.start.velocity;
    fc.start_acceleration = req.start.acceleration;
    fc.end_velocity = Vec3(end_vel * std::min(1.0, tscale));
    fc.end_acceleration = Vec3::Zero();
    if (p == 3) interpolate_cubic(m.waypoints, dt, req.start.velocity, *fc.end_velocity, m.q, m.scratch);
    else m.q = spline::fit_waypoints(m.waypoints, fc).control_points();
    pin_start_state(m.q, p, dt, req.start);
    charge(res.guess_ms);
    const int first_free = p;
    const int n = static_cast<int>(m.q.cols());

    // ---------------- terms ----------------------------------------------
    m.feas.set_limits(FeasibilityLimits{vmax, amax, c.max_jerk});
    m.obs.set_clearance(c.obstacle_clearance);
    ReciprocalCost::Config rc{c.swarm_clearance, c.swarm_z_scale, c.swarm_check_fraction};
    m.recip.set_config(rc);
    m.recip.set_neighbours(req.neighbours);
    TerminalCost::Target tg;
    tg.position = target;
    tg.position_weight = 1.0;
    if (!clipped) {
      tg.velocity = req.goal_velocity;
      tg.velocity_weight = 1.0;
      tg.acceleration_weight = 0.1;
    }
    m.terminal.set_target(tg);
    AltitudeCost::Limits al;
    al.z_min = z_lo;
    al.z_max = z_hi;
    al.margin = c.altitude_margin;
    m.altitude.set_limits(al);
    // The first time the curve is free: before it, blocked samples belong
    // to the start's own inflation (start_blocked) and are not collisions.
    // Samples of the final check: spaced at most check_dist at
    // check_speed_factor x v_max (a curve a little over its limits still
    // skips no cell).
    auto check_samples = [&](double cur_dt) {
      return std::max(2, static_cast<int>(std::ceil(cur_dt * c.check_speed_factor * vmax / check_dist)));
    };
    // The first sample time at which the curve is free (start_blocked only;
    // it must leave within a second, a curve that lingers is checked whole).
    // Inside the stretch the curve must not go deeper toward the sensed
    // obstacle than where it starts: its clearance to raw evidence (within
    // the inflation less one cell, where the body itself would touch) may
    // not fall below the start's; a curve that does is checked whole.
    const double deep_r = std::max(0.0, map.inflation() - res_map);
    const double start_clear = start_blocked ? raw_clearance(map, req.start.position, deep_r) : deep_r;
    // From the inflation's edge (on_edge), the same with the crossing
    // first: free, then across the inflated band (never closer to sensed
    // cells than the start, up to the inflation, less half a cell, and not
    // out of the altitude band), free from then on; within the second.
    const double floor_clear = on_edge ? std::min(edge_clear, map.inflation()) - 0.5 * res_map
                                       : std::min(deep_r, start_clear) - 0.5 * res_map;
    const double clear_reach = on_edge ? edge_r : deep_r;
    auto free_from = [&](const ControlPoints& q, double cur_dt, const CurveSampler& smp) {
      if (!start_blocked && !on_edge) return req.start_time;
      bool crossed = !on_edge;  // a blocked start is inside the band already
      const int segs = static_cast<int>(q.cols()) - p;
      for (int k = 0; k < segs; ++k)
        for (int a = 0; a < smp.samples(); ++a) {
          const double t = req.start_time + (k + smp.x(a)) * cur_dt;
          if (t > req.start_time + 1.0) return req.start_time;
          const Vec3 x = smp.at(q, k, a);
          if (!blocked(x)) {
            if (crossed) return t;
            continue;
          }
          if (on_edge && (!bounds.contains(x) || x.z() < z_lo || x.z() > z_hi ||
                          map.raw_state(x) == map::CellState::kOccupied))
            return req.start_time;
          if (raw_clearance(map, x, clear_reach) < floor_clear) return req.start_time;
          crossed = true;
        }
      return req.start_time;
    };
    // Until t_seen the curve must stay in space the map has seen
    // (PlannerConfig::seen_stopping_prefix), outside the start's own
    // inflation radius (a sensor's near field may never be seen).
    const double t_seen = seen_stretch_end(c, req.start_time, req.start.velocity.norm(), vmax, amax);
    const double near_start2 = map.inflation() * map.inflation();
    bool unseen = false;  // the last first_blocked() stopped at an unknown cell
    Vec3 unseen_at = Vec3::Zero();  // ... at this point
    // The final check: the first blocked sample time after free_from, or none.
    auto first_blocked = [&](const ControlPoints& q, double cur_dt) -> std::optional<double> {
      m.check_sampler.set(p, check_samples(cur_dt), 0.0);
      const CurveSampler& smp = m.check_sampler;
      const double t_free = free_from(q, cur_dt, smp);
      const int segs = static_cast<int>(q.cols()) - p;
      unseen = false;
      // Work: the samples of the whole curve (most checks pass).
      budget.charge(kCheckSampleUnits * segs * smp.samples());
      for (int k = 0; k < segs; ++k)
        for (int a = 0; a < smp.samples(); ++a) {
          const double t = req.start_time + (k + smp.x(a)) * cur_dt;
          if (t < t_free) continue;
          const Vec3 x = smp.at(q, k, a);
          if (blocked(x)) return t;
          if (t <= t_seen && (x - req.start.position).squaredNorm() > near_start2 &&
              map.state(x) == map::CellState::kUnknown) {
            unseen = true;
            unseen_at = x;
            return t;
          }
        }
      // The end point (x = 1 of the last segment).
      Vec3 e = Vec3::Zero();
      {
        double w[spline::kMaxDegree + 1];
        spline::UniformBSpline::basis(p, 1.0, 0, 1.0, w);
        for (int jj = 0; jj <= p; ++jj) e += w[jj] * q.col(segs - 1 + jj);
      }
      if (blocked(e)) return req.start_time + segs * cur_dt;
      return std::nullopt;
    };
    double lambda_c = c.lambda_c;
    double lambda_d = c.lambda_d;
    auto build_terms = [&] {
      m.terms.clear();
      m.terms.push_back({c.lambda_s, &m.smooth});
      m.terms.push_back({lambda_d, &m.feas});
      m.terms.push_back({lambda_c, &m.obs});
      if (req.neighbours && !req.neighbours->empty()) m.terms.push_back({c.lambda_w, &m.recip});
      m.terms.push_back({c.lambda_terminal, &m.terminal});
      if (c.lambda_altitude > 0.0) m.terms.push_back({c.lambda_altitude, &m.altitude});
      for (const WeightedTerm& t : req.extra_terms) m.terms.push_back(t);
    };

    // ---------------- front end: anchors for colliding control points ----
    // Marks control points whose own position, or the curve where they have
    // the most influence, is occupied. With only_new, a point counts only if
    // none of its anchors already has it behind the surface (d < 0).
    auto mark = [&](double cur_dt, bool only_new) {
      m.marked.assign(static_cast<std::size_t>(n), 0);
      bool any = false;
      m.mark_sampler.set(p, std::max(3, static_cast<int>(std::ceil(2.0 * vmax * cur_dt / res_map)) + 1), 0.5);
      const CurveSampler& smp = m.mark_sampler;
      const double t_free = free_from(m.q, cur_dt, smp);
      for (int i = first_free; i < n; ++i)
        if (req.start_time + (i - 0.5 * (p - 1)) * cur_dt >= t_free && blocked(m.q.col(i)))
          m.marked[static_cast<std::size_t>(i)] = 1;
      const int segs = n - p;
      for (int k = 0; k < segs; ++k) {
        for (int a = 0; a < smp.samples(); ++a) {
          const double x = smp.x(a);
          const double ts = req.start_time + (k + x) * cur_dt;
          if (ts < t_free || !blocked(smp.at(m.q, k, a))) continue;
          if (c.mark_segment_interior && p >= 2) {
            // Every interior control point of the segment shapes the curve here.
            for (int i = k + 1; i <= k + p - 1; ++i) m.marked[static_cast<std::size_t>(std::clamp(i, first_free, n - 1))] = 1;
          } else {
            int i = p >= 2 ? k + 1 + std::min(p - 2, static_cast<int>(std::floor(x * (p - 1)))) : k + (x >= 0.5);
            m.marked[static_cast<std::size_t>(std::clamp(i, first_free, n - 1))] = 1;
          }
        }
      }
      for (int i = first_free; i < n; ++i) {
        if (!m.marked[static_cast<std::size_t>(i)]) continue;
        if (only_new && i < m.obs.num_control_points()) {
          for (const Anchor& an : m.obs.anchors(i))
            if ((m.q.col(i) - an.p).dot(an.v) < 0.0 && (m.q.col(i) - an.p).norm() < c.anchor_relevance) {
              m.marked[static_cast<std::size_t>(i)] = 0;
              break;
            }
        }
        any = any || m.marked[static_cast<std::size_t>(i)];
      }
      return any;
    };
    // Anchors for every marked run; false when A* finds no way.
    auto anchor_runs = [&]() -> bool {
      const auto fe0 = Clock::now();
      bool ok = true;
      for (int a = first_free; a < n;) {
        if (!m.marked[static_cast<std::size_t>(a)]) {
          ++a;
          continue;
        }
        int b = a;
        while (b + 1 < n && m.marked[static_cast<std::size_t>(b + 1)]) ++b;
        // Ends of the A* search: the nearest free control points before and
        // after the run (the start or the local goal when none is free).
        Vec3 from = req.start.position;
        for (int k = a - 1; k >= 0; --k)
          if (!blocked(m.q.col(k))) {
            from = m.q.col(k);
            break;
          }
        Vec3 to = target;
        for (int k = b + 1; k < n; ++k)
          if (!blocked(m.q.col(k))) {
            to = m.q.col(k);
            break;
          }
        const AStarStatus st = m.astar.search(map, from, to, m.path);
        if (st != AStarStatus::kFound) {
          ok = false;
          a = b + 1;
          continue;
        }
        for (int jj = a; jj <= b; ++jj) {
          const Vec3 qj = m.q.col(jj);
          Vec3 normal = (jj + 1 < n ? Vec3(m.q.col(jj + 1)) : qj) - m.q.col(jj - 1);
          if (normal.norm() < 1e-9) normal = to - from;
          normal.normalize();
          // Cut the path by the plane through Q_j with this normal.
          Vec3 cross = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
          for (std::size_t k = 1; k < m.path.size(); ++k) {
            const double d0 = (m.path[k - 1] - qj).dot(normal), d1 = (m.path[k] - qj).dot(normal);
            if (d0 <= 0.0 && d1 > 0.0) {
              const double t = d0 / (d0 - d1);
              cross = m.path[k - 1] + t * (m.path[k] - m.path[k - 1]);
              break;
            }
          }
          if (!cross.allFinite()) {
            double best = std::numeric_limits<double>::infinity();
            for (const Vec3& pp : m.path)
              if ((pp - qj).squaredNorm() < best) {
                best = (pp - qj).squaredNorm();
                cross = pp;
              }
          }
          Vec3 v = cross - qj;
          const double len = v.norm();
          if (len < 1e-6) continue;
          v /= len;
          // Surface point: first free position from Q_j toward the path.
          const double step = 0.5 * res_map;
          Vec3 surf = cross;
          for (double s = 0.0; s <= len; s += step) {
            const Vec3 x = qj + s * v;
            if (!blocked(x)) {
              surf = x;
              break;
            }
          }
          m.obs.add_anchor(jj, Anchor{surf, v});
        }
        a = b + 1;
      }
      res.front_end_ms += std::chrono::duration<double, std::milli>(Clock::now() - fe0).count();
      return ok;
    };

    m.obs.reset(n);
    if (mark(dt, false) && !anchor_runs()) {
      charge(res.check_ms);
      return fail(PlanFailure::kNoPath, "A* found no path around a colliding run of control points");
    }
    charge(res.check_ms);

    // ---------------- optimize / rebound / raise / re-allocate ----------
    // Every repair (rebound, weight raise, re-allocation) is one more solve;
    // none starts once the CPU budget is spent: the current curve is then
    // checked and judged as it is.
    int reallocs = 0;
    std::optional<double> coll;
    double ratio = 0.0;
    bool checked = false;  // coll holds the final check of the current q
    for (;;) {
      if (res.solves > 0 && out_of_time()) {
        res.budget_exhausted = true;
        break;
      }
      checked = false;
      build_terms();
      const SolveResult sr = m.optimizer.minimize(m.q, p, dt, req.start_time, first_free, 0, m.terms);
      charge(res.solve_ms);
      if (sr.detail == "time budget") res.budget_exhausted = true;
      ++res.solves;
      res.iterations += sr.iterations;
      res.evaluations += sr.evaluations;
      if (sr.status == SolveStatus::kFailed) {
        res.trajectory = spline::UniformBSpline(m.q, p, dt, req.start_time);
        return fail(PlanFailure::kOptimizerFailed, "optimizer: " + sr.detail);
      }
      // Rebound: control points that met new obstacles during the solve.
      if (res.rebounds < c.max_rebounds && !res.budget_exhausted && mark(dt, true)) {
        ++res.rebounds;
        // A run A* finds no way round keeps the anchors it has; the final
        // check judges the result (and other topologies follow if it fails).
        const bool ok = anchor_runs();
        charge(res.check_ms);
        if (!ok) res.rebound_without_path = true;
        continue;
      }
      const spline::UniformBSpline traj(m.q, p, dt, req.start_time);
      coll = first_blocked(m.q, dt);
      checked = true;
      charge(res.check_ms);
      if (res.budget_exhausted) break;
      if (coll) {
        // Raising lambda_c pushes from obstacles, not out of unseen space.
        if (!unseen && res.weight_raises < c.max_weight_raises) {
          ++res.weight_raises;
          lambda_c *= c.weight_raise_factor;
          if (mark(dt, true)) anchor_runs();
          charge(res.check_ms);
          continue;
        }
        break;
      }
      ratio = limit_ratio(m.q, p, dt, first_free, vmax, amax);
      if (ratio > 1.0 + c.reallocation_tolerance && reallocs < c.max_time_reallocations) {
        // Time re-allocation: stretch the knot span and refit the same path.
        ++reallocs;
        res.time_reallocated = true;
        lambda_d *= c.reallocation_feasibility_factor;  // the soft limit lost once: weigh it more
        const double new_dt = dt * ratio;
        m.waypoints.clear();
        for (int k = 0; k <= traj.num_segments(); ++k) m.waypoints.push_back(traj.position(req.start_time + k * dt));
        spline::FitConfig rf = fc;
        rf.knot_span = new_dt;
        rf.end_velocity = traj.velocity(traj.end_time()) / ratio;
        rf.end_acceleration = traj.acceleration(traj.end_time()) / (ratio * ratio);
        if (p == 3) interpolate_cubic(m.waypoints, new_dt, req.start.velocity, *rf.end_velocity, m.q, m.scratch);
        else m.q = spline::fit_waypoints(m.waypoints, rf).control_points();
        pin_start_state(m.q, p, new_dt, req.start);
        dt = new_dt;
        m.obs.reset(n);
        const bool bad = mark(dt, false) && !anchor_runs();
        charge(res.check_ms);
        if (bad) return fail(PlanFailure::kNoPath, "A* found no path after time re-allocation");
        continue;
      }
      break;
    }
    if (!checked) {
      coll = first_blocked(m.q, dt);
      charge(res.check_ms);
    }

    // ---------------- result ---------------------------------------------
    res.trajectory = spline::UniformBSpline(m.q, p, dt, req.start_time);
    res.knot_span = dt;
    res.collision_time = coll;
    {
      ControlPoints g = ControlPoints::Zero(3, n);
      const SplineView view{m.q, p, dt, req.start_time, first_free};
      res.costs.clear();
      res.total_cost = 0.0;
      for (const WeightedTerm& t : m.terms) {
        const double v = t.term->evaluate(view, g);
        res.costs.push_back(TermCost{t.term->name(), t.weight, v});
        res.total_cost += t.weight * v;
      }
    }
    ratio = limit_ratio(m.q, p, dt, first_free, vmax, amax);
    const double dur = res.trajectory.duration();
    const std::string found =
        coll ? std::string(unseen ? "final check: unseen space within the stopping distance at t = "
                                  : "final check: collision at t = ") +
                   std::to_string(*coll) + " s" +
                   (unseen ? " (" + std::to_string(unseen_at.x()) + ", " + std::to_string(unseen_at.y()) + ", " +
                                 std::to_string(unseen_at.z()) + ")"
                           : std::string())
             : std::string();
    if (coll && ratio > c.approximate_limit_ratio) {
      res.status = PlanStatus::kFailed;
      res.reason = PlanFailure::kCollision;
      res.detail = found + " and control points exceed v_max / a_max by factor " + std::to_string(ratio);
    } else if (coll) {
      const bool early = unseen || *coll < req.start_time + c.safe_fraction * dur;
      res.status = early ? PlanStatus::kFailed : PlanStatus::kApproximate;
      res.reason = PlanFailure::kCollision;
      res.detail = found + (early ? "" : " (beyond the safe fraction)");
    } else if (ratio > 1.0 + c.reallocation_tolerance) {
      res.status = ratio <= c.approximate_limit_ratio ? PlanStatus::kApproximate : PlanStatus::kFailed;
      res.reason = PlanFailure::kLimitsExceeded;
      res.detail = "control points exceed v_max / a_max by factor " + std::to_string(ratio);
    } else {
      res.status = PlanStatus::kSafe;
      res.reason = PlanFailure::kNone;
    }
    // The other drones: J_w is a soft term; a usable plan must also keep
    // conflict_distance from every neighbour over the part J_w checks.
    if (res.status != PlanStatus::kFailed && req.neighbours && !req.neighbours->empty()) {
      const double t1 = req.start_time + c.swarm_check_fraction * dur;
      if (const auto cf = first_conflict(res.trajectory, *req.neighbours, req.start_time, t1, 0.05,
                                         c.conflict_distance, ConflictRule::kNoCloserThanAtStart)) {
        res.status = PlanStatus::kFailed;
        res.reason = PlanFailure::kDroneConflict;
        res.detail = "final check: " + std::to_string(cf->distance) + " m from drone " +
                     std::to_string(cf->neighbour) + " at t = " + std::to_string(cf->time) + " s";
      }
    }
    charge(res.check_ms);
    res.compute_ms = elapsed_ms();
    return res;
  } catch (const std::exception& e) {
    return fail(PlanFailure::kInvalidRequest, std::string("internal: ") + e.what());
  }
}

}  // namespace vcore::opt
