#include "vcore/opt/local_planner.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>

#include "vcore/spline/fit.hpp"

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
  require(finite_pos(swarm_clearance), "PlannerConfig.swarm_clearance", swarm_clearance, "must be finite and > 0");
  require(finite_pos(swarm_z_scale), "PlannerConfig.swarm_z_scale", swarm_z_scale, "must be finite and > 0");
  require(swarm_check_fraction > 0.0 && swarm_check_fraction <= 1.0, "PlannerConfig.swarm_check_fraction",
          swarm_check_fraction, "must be in (0, 1]");
  require(finite_pos(planning_horizon), "PlannerConfig.planning_horizon", planning_horizon, "must be finite and > 0");
  require(max_rebounds >= 0, "PlannerConfig.max_rebounds", max_rebounds, "must be >= 0");
  require(max_weight_raises >= 0, "PlannerConfig.max_weight_raises", max_weight_raises, "must be >= 0");
  require(max_time_reallocations >= 0, "PlannerConfig.max_time_reallocations", max_time_reallocations, "must be >= 0");
  require(finite_nonneg(reallocation_tolerance), "PlannerConfig.reallocation_tolerance", reallocation_tolerance,
          "must be finite and >= 0");
  require(degree >= 1 && degree <= spline::kMaxDegree, "PlannerConfig.degree", degree, "must be in [1, 15]");
  require(finite_nonneg(check_step), "PlannerConfig.check_step", check_step, "must be finite and >= 0 (0 = auto)");
  require(safe_fraction > 0.0 && safe_fraction <= 1.0, "PlannerConfig.safe_fraction", safe_fraction,
          "must be in (0, 1]");
  require(finite_pos(anchor_relevance), "PlannerConfig.anchor_relevance", anchor_relevance, "must be finite and > 0");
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

std::optional<Conflict> first_conflict(const spline::UniformBSpline& traj, const std::vector<Neighbour>& neighbours,
                                       double t0, double t1, double step, double min_distance) {
  if (traj.empty() || neighbours.empty() || !(step > 0.0) || !std::isfinite(t0) || !std::isfinite(t1))
    return std::nullopt;
  t0 = std::max(t0, traj.start_time());
  t1 = std::min(t1, traj.end_time());
  if (t1 < t0) return std::nullopt;
  const double d2 = min_distance * min_distance;
  auto check = [&](double t) -> std::optional<Conflict> {
    const Vec3 x = traj.position(t);
    for (const Neighbour& nb : neighbours) {
      if (nb.trajectory.empty()) continue;
      const double tn = std::clamp(t, nb.trajectory.start_time(), nb.trajectory.end_time());
      const double dd = (nb.trajectory.position(tn) - x).squaredNorm();
      if (dd < d2) return Conflict{t, nb.id, std::sqrt(dd)};
    }
    return std::nullopt;
  };
  for (double t = t0; t < t1; t += step)
    if (auto c = check(t)) return c;
  return check(t1);
}

using Clock = std::chrono::steady_clock;

struct LocalPlanner::Impl {
  explicit Impl(const PlannerConfig& c)
      : smooth(3), feas(FeasibilityLimits{c.max_vel, c.max_acc, c.max_jerk}), obs(c.obstacle_clearance),
        optimizer(c.solver), astar(c.astar) {}
  SmoothnessCost smooth;
  FeasibilityCost feas;
  ObstacleCost obs;
  ReciprocalCost recip;
  TerminalCost terminal;
  Optimizer optimizer;
  AStar astar;
  std::vector<WeightedTerm> terms;
  Vec3List polyline, waypoints, path;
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

namespace {

/// Overwrite the first p control points so that derivatives 0..p-1 at t_0
/// match the start state (orders 0..2) and the current spline (orders >= 3).
void pin_start_state(ControlPoints& q, int p, double dt, const State& st) {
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

PlanResult LocalPlanner::plan(const PlanRequest& req) {
  PlanResult first = plan_once(req);
  if (!config_.retry_with_astar_guess || first.status != PlanStatus::kFailed ||
      (first.reason != PlanFailure::kCollision && first.reason != PlanFailure::kNoPath))
    return first;
  // Second topology: guess along an A* path from the start to the local goal.
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const AStarStatus st = m.astar.search(*req.map, req.start.position, first.local_goal, m.path);
  if (st != AStarStatus::kFound || m.path.size() < 2) {
    first.compute_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return first;
  }
  PlanRequest again = req;
  again.previous = nullptr;
  again.local_goal = first.local_goal;
  again.via_points.clear();
  // Thin the cell path to points about d_cp apart (keeps the guess smooth).
  double acc = 0.0;
  for (std::size_t i = 1; i + 1 < m.path.size(); ++i) {
    acc += (m.path[i] - m.path[i - 1]).norm();
    if (acc >= config_.control_point_spacing) {
      again.via_points.push_back(m.path[i]);
      acc = 0.0;
    }
  }
  PlanResult second = plan_once(again);
  const double extra = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  PlanResult& out = second.status != PlanStatus::kFailed ? second : first;
  out.retried = true;
  out.iterations = first.iterations + second.iterations;
  out.evaluations = first.evaluations + second.evaluations;
  out.solves = first.solves + second.solves;
  out.compute_ms = first.compute_ms + extra;
  out.front_end_ms = first.front_end_ms + second.front_end_ms;
  return std::move(out);
}

PlanResult LocalPlanner::plan_once(const PlanRequest& req) {
  const auto t_start = Clock::now();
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
    // Planning treats positions outside the map as obstacles (the drone
    // must not leave the mapped volume, e.g. under the floor).
    auto blocked = [&](const Vec3& x) { return !bounds.contains(x) || map.is_occupied(x); };
    if (!bounds.contains(req.start.position))
      return fail(PlanFailure::kInvalidRequest, "PlanRequest.start.position: outside the map bounds");
    if (map.is_occupied(req.start.position))
      return fail(PlanFailure::kStartInObstacle, "start position is occupied on the inflated map");
    if (!map.contains(req.local_goal)) return fail(PlanFailure::kGoalOutsideMap, "local goal outside map bounds");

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
      double last_d = (req.local_goal - req.start.position).norm();
      for (double t = req.start_time + dt; t < req.previous->end_time(); t += dt) {
        const Vec3 x = req.previous->position(t);
        const double d = (req.local_goal - x).norm();
        if (!x.allFinite() || d >= last_d) break;
        last_d = d;
        m.polyline.push_back(x);
      }
    }
    m.polyline.push_back(req.local_goal);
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
    const double ds = std::max(0.02, L / 400.0);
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
    m.q = spline::fit_waypoints(m.waypoints, fc).control_points();
    pin_start_state(m.q, p, dt, req.start);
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
    double lambda_c = c.lambda_c;
    double lambda_d = c.lambda_d;
    auto build_terms = [&] {
      m.terms.clear();
      m.terms.push_back({c.lambda_s, &m.smooth});
      m.terms.push_back({lambda_d, &m.feas});
      m.terms.push_back({lambda_c, &m.obs});
      if (req.neighbours && !req.neighbours->empty()) m.terms.push_back({c.lambda_w, &m.recip});
      m.terms.push_back({c.lambda_terminal, &m.terminal});
      for (const WeightedTerm& t : req.extra_terms) m.terms.push_back(t);
    };

    // ---------------- front end: anchors for colliding control points ----
    // Marks control points whose own position, or the curve where they have
    // the most influence, is occupied. With only_new, a point counts only if
    // none of its anchors already has it behind the surface (d < 0).
    auto mark = [&](double cur_dt, bool only_new) {
      m.marked.assign(static_cast<std::size_t>(n), 0);
      bool any = false;
      for (int i = first_free; i < n; ++i)
        if (blocked(m.q.col(i))) m.marked[static_cast<std::size_t>(i)] = 1;
      const spline::UniformBSpline s(m.q, p, cur_dt, req.start_time);
      const int samples = std::max(3, static_cast<int>(std::ceil(2.0 * vmax * cur_dt / res_map)) + 1);
      for (int k = 0; k < s.num_segments(); ++k) {
        for (int a = 0; a < samples; ++a) {
          const double x = (a + 0.5) / samples;
          if (!blocked(s.position(req.start_time + (k + x) * cur_dt))) continue;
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
        Vec3 from = m.q.col(a - 1);
        if (blocked(from)) from = req.start.position;
        Vec3 to = b + 1 < n ? Vec3(m.q.col(b + 1)) : target;
        if (blocked(to)) to = target;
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
    if (mark(dt, false) && !anchor_runs())
      return fail(PlanFailure::kNoPath, "A* found no path around a colliding run of control points");

    // ---------------- optimize / rebound / raise / re-allocate ----------
    int reallocs = 0;
    std::optional<double> coll;
    double ratio = 0.0;
    for (;;) {
      build_terms();
      const SolveResult sr = m.optimizer.minimize(m.q, p, dt, req.start_time, first_free, 0, m.terms);
      ++res.solves;
      res.iterations += sr.iterations;
      res.evaluations += sr.evaluations;
      if (sr.status == SolveStatus::kFailed) {
        res.trajectory = spline::UniformBSpline(m.q, p, dt, req.start_time);
        return fail(PlanFailure::kOptimizerFailed, "optimizer: " + sr.detail);
      }
      // Rebound: control points that met new obstacles during the solve.
      if (res.rebounds < c.max_rebounds && mark(dt, true)) {
        ++res.rebounds;
        if (!anchor_runs()) return fail(PlanFailure::kNoPath, "A* found no path during rebound");
        continue;
      }
      const spline::UniformBSpline traj(m.q, p, dt, req.start_time);
      coll = first_collision(traj, map, traj.start_time(), traj.end_time(), check_dist / (1.8 * vmax), true);
      if (coll) {
        if (res.weight_raises < c.max_weight_raises) {
          ++res.weight_raises;
          lambda_c *= 2.0;
          if (mark(dt, true)) anchor_runs();
          continue;
        }
        break;
      }
      ratio = limit_ratio(m.q, p, dt, first_free, vmax, amax);
      if (ratio > 1.0 + c.reallocation_tolerance && reallocs < c.max_time_reallocations) {
        // Time re-allocation: stretch the knot span and refit the same path.
        ++reallocs;
        res.time_reallocated = true;
        lambda_d *= 4.0;  // the soft limit lost against the other terms once: weigh it more
        const double new_dt = dt * ratio;
        m.waypoints.clear();
        for (int k = 0; k <= traj.num_segments(); ++k) m.waypoints.push_back(traj.position(req.start_time + k * dt));
        spline::FitConfig rf = fc;
        rf.knot_span = new_dt;
        rf.end_velocity = traj.velocity(traj.end_time()) / ratio;
        rf.end_acceleration = traj.acceleration(traj.end_time()) / (ratio * ratio);
        m.q = spline::fit_waypoints(m.waypoints, rf).control_points();
        pin_start_state(m.q, p, new_dt, req.start);
        dt = new_dt;
        m.obs.reset(n);
        if (mark(dt, false) && !anchor_runs())
          return fail(PlanFailure::kNoPath, "A* found no path after time re-allocation");
        continue;
      }
      break;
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
    if (coll && ratio > 1.05) {
      res.status = PlanStatus::kFailed;
      res.reason = PlanFailure::kCollision;
      res.detail = "final check: collision at t = " + std::to_string(*coll) +
                   " s and control points exceed v_max / a_max by factor " + std::to_string(ratio);
    } else if (coll) {
      const bool early = *coll < req.start_time + c.safe_fraction * dur;
      res.status = early ? PlanStatus::kFailed : PlanStatus::kApproximate;
      res.reason = PlanFailure::kCollision;
      res.detail = "final check: collision at t = " + std::to_string(*coll) + " s" +
                   (early ? "" : " (beyond the safe fraction)");
    } else if (ratio > 1.0 + c.reallocation_tolerance) {
      res.status = ratio <= 1.05 ? PlanStatus::kApproximate : PlanStatus::kFailed;
      res.reason = PlanFailure::kLimitsExceeded;
      res.detail = "control points exceed v_max / a_max by factor " + std::to_string(ratio);
    } else {
      res.status = PlanStatus::kSafe;
      res.reason = PlanFailure::kNone;
    }
    res.compute_ms = elapsed_ms();
    return res;
  } catch (const std::exception& e) {
    return fail(PlanFailure::kInvalidRequest, std::string("internal: ") + e.what());
  }
}

}  // namespace vcore::opt
