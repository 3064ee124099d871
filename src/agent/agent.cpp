#include "vcore/agent/agent.hpp"

#include <chrono>
#include <limits>
#include <ostream>

#include "vcore/comm/validate.hpp"
#include "vcore/core/error.hpp"
#include "vcore/core/log.hpp"
#include "vcore/formation/core_penalty.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/core_track.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/formation/laplacian_cost.hpp"
#include "vcore/formation/speed_allocation.hpp"
#include "vcore/opt/local_planner.hpp"
#include "vcore/spline/fit.hpp"

namespace vcore::agent {

const char* to_string(FormationMode m) noexcept {
  switch (m) {
    case FormationMode::kVirtualCore: return "virtual_core";
    case FormationMode::kLaplacian: return "laplacian";
    case FormationMode::kNone: return "none";
  }
  return "?";
}

const char* to_string(AgentStatus s) noexcept {
  switch (s) {
    case AgentStatus::kIdle: return "idle";
    case AgentStatus::kWaitingForCore: return "waiting_for_core";
    case AgentStatus::kPlanned: return "planned";
    case AgentStatus::kApproximate: return "approximate";
    case AgentStatus::kPlanFailed: return "plan_failed";
    case AgentStatus::kEmergencyStop: return "emergency_stop";
    case AgentStatus::kArrived: return "arrived";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, AgentStatus s) { return os << to_string(s); }

void AgentConfig::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  require(num_drones >= 1, "AgentConfig.num_drones", num_drones, "must be >= 1");
  require(static_cast<int>(starts.size()) == num_drones, "AgentConfig.starts", starts.size(),
          "need one start per drone");
  require(static_cast<int>(goals.size()) == num_drones, "AgentConfig.goals", goals.size(),
          "need one goal per drone");
  for (std::size_t i = 0; i < starts.size(); ++i) {
    if (!starts[i].allFinite()) throw ConfigError("AgentConfig.starts[" + std::to_string(i) + "]", "must be finite");
    if (!goals[i].allFinite()) throw ConfigError("AgentConfig.goals[" + std::to_string(i) + "]", "must be finite");
  }
  require(pos(max_speed), "AgentConfig.max_speed", max_speed, "must be finite and > 0");
  require(pos(max_acc), "AgentConfig.max_acc", max_acc, "must be finite and > 0");
  require(pos(core_speed), "AgentConfig.core_speed", core_speed, "must be finite and > 0");
  require(pos(radius_margin), "AgentConfig.radius_margin", radius_margin,
          "must be > 0 (R must be above xi_max)");
  require(nonneg(lambda_smooth), "AgentConfig.lambda_smooth", lambda_smooth, "must be >= 0");
  require(nonneg(lambda_feasibility), "AgentConfig.lambda_feasibility", lambda_feasibility, "must be >= 0");
  require(nonneg(lambda_collision), "AgentConfig.lambda_collision", lambda_collision, "must be >= 0");
  require(nonneg(lambda_swarm), "AgentConfig.lambda_swarm", lambda_swarm, "must be >= 0");
  require(nonneg(lambda_core), "AgentConfig.lambda_core", lambda_core, "must be >= 0");
  require(pos(planning_horizon), "AgentConfig.planning_horizon", planning_horizon, "must be > 0");
  require(pos(replan_period), "AgentConfig.replan_period", replan_period, "must be > 0");
  require(pos(safety_check_period), "AgentConfig.safety_check_period", safety_check_period, "must be > 0");
  require(pos(goal_tolerance), "AgentConfig.goal_tolerance", goal_tolerance, "must be > 0");
  require(nonneg(speed_allocation_start), "AgentConfig.speed_allocation_start", speed_allocation_start,
          "must be >= 0");
  require(pos(speed_allocation_period), "AgentConfig.speed_allocation_period", speed_allocation_period,
          "must be > 0");
  require(nonneg(deviation_tau), "AgentConfig.deviation_tau", deviation_tau, "must be >= 0");
  require(pos(check_horizon), "AgentConfig.check_horizon", check_horizon, "must be > 0");
  require(pos(large_obstacle_delta), "AgentConfig.large_obstacle_delta", large_obstacle_delta, "must be > 0");
  require(core_planner >= 0 && core_planner < num_drones, "AgentConfig.core_planner", core_planner,
          "must be a drone id");
}

namespace {

double now_ms() {
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

comm::SplineData to_data(const spline::UniformBSpline& s) {
  return comm::SplineData{s.degree(), s.knot_span(), s.start_time(), s.control_points()};
}

spline::UniformBSpline from_data(const comm::SplineData& d) {
  return spline::UniformBSpline(d.control_points, d.degree, d.knot_span, d.start_time);
}

}  // namespace

struct Agent::Impl {
  AgentConfig cfg;
  DroneId id;
  const map::OccupancyMap* map;
  formation::FormationTemplate tmpl;
  opt::LocalPlanner planner;
  formation::CorePenalty core_penalty;
  std::optional<formation::LaplacianFormationCost> laplacian;
  formation::SpeedAllocationConfig alloc_cfg;
  formation::CoreConfig core_cfg;
  comm::ValidationLimits limits;
  comm::MessageStats msg_stats;

  std::optional<spline::UniformBSpline> traj;
  formation::CoreTrack core_track;
  const spline::UniformBSpline* core = nullptr;  // &core_track.core() once there is one
  std::uint32_t seq = 0;

  std::vector<std::optional<spline::UniformBSpline>> others;  // by drone id
  std::vector<opt::Neighbour> neighbours;
  bool neighbours_dirty = true;

  State odom;
  bool have_odom = false;
  double last_replan = -std::numeric_limits<double>::infinity();
  double last_check = -std::numeric_limits<double>::infinity();
  double last_alloc = -std::numeric_limits<double>::infinity();
  double first_plan_time = std::numeric_limits<double>::quiet_NaN();
  double v_alloc;
  bool replan_requested = true;
  std::string replan_reason = "first plan";
  bool arrived = false;
  AgentStats stats;

  Impl(const AgentConfig& c, DroneId i, const map::OccupancyMap& m)
      : cfg(c),
        id(i),
        map(&m),
        tmpl(c.starts, c.goals, formation::FormationConfig{c.radius_margin, std::nullopt}),
        planner(make_planner_config(c)),
        core_penalty(formation::CorePenaltyConfig{tmpl.radius(), false}),
        v_alloc(c.max_speed) {
    if (c.mode == FormationMode::kLaplacian && c.num_drones >= 2)
      laplacian.emplace(tmpl.offsets(), id);
    alloc_cfg.tau = c.deviation_tau;
    alloc_cfg.check_horizon = c.check_horizon;
    alloc_cfg.validate();
    core_cfg.speed = c.core_speed;
    core_cfg.max_acc = c.max_acc;
    core_cfg.validate();
    limits.num_drones = c.num_drones;
    comm::check_limits(limits);
    others.resize(c.num_drones);
    odom.position = c.starts[id];
  }

  static opt::PlannerConfig make_planner_config(const AgentConfig& c) {
    opt::PlannerConfig p;
    p.lambda_s = c.lambda_smooth;
    p.lambda_d = c.lambda_feasibility;
    p.lambda_c = c.lambda_collision;
    p.lambda_w = c.lambda_swarm;
    p.max_vel = c.max_speed;
    p.max_acc = c.max_acc;
    p.planning_horizon = c.planning_horizon;
    p.validate();
    return p;
  }

  const Vec3& goal() const { return cfg.goals[id]; }

  void rebuild_neighbours() {
    if (!neighbours_dirty) return;
    neighbours.clear();
    for (int j = 0; j < cfg.num_drones; ++j)
      if (j != id && others[j]) neighbours.push_back(opt::Neighbour{j, *others[j]});
    neighbours_dirty = false;
  }

  bool apply_core(const spline::UniformBSpline& s, std::uint32_t version, DroneId issuer) {
    // Ordered by (version, issuer); a stale or duplicate update never rolls back.
    if (core_track.update(version, issuer, s) != formation::CoreUpdateStatus::kApplied) {
      ++stats.core_updates_refused;
      return false;
    }
    core = &core_track.core();
    core_penalty.set_core(core);
    ++stats.core_updates;
    replan_requested = true;
    replan_reason = "new core";
    return true;
  }

  void on_message(const comm::Message& msg, double /*now*/) {
    if (msg_stats.check(msg, limits) != comm::Rejection::kNone || comm::sender_of(msg) == id) {
      ++stats.messages_refused;
      return;
    }
    try {
      if (const auto* t = std::get_if<comm::TrajectoryMsg>(&msg)) {
        others[t->sender] = from_data(t->spline);
        neighbours_dirty = true;
        if (laplacian) laplacian->set_trajectory(t->sender, &*others[t->sender]);
      } else if (const auto* c = std::get_if<comm::CoreTrajectoryMsg>(&msg)) {
        if (cfg.mode == FormationMode::kVirtualCore) apply_core(from_data(c->spline), c->version, c->sender);
      }
      ++stats.messages_accepted;
    } catch (const Error&) {
      // validate() accepted it, but the spline constructor refused: count, drop.
      ++stats.messages_refused;
    }
  }

  /// Start state of a replan: on the current trajectory when we fly it
  /// (smooth hand-over, as [14]), the odometry otherwise.
  State start_state(double now) const {
    if (traj && now <= traj->end_time() && have_odom &&
        (traj->position(now) - odom.position).norm() < 0.5) {
      return State{traj->position(now), traj->velocity(now), traj->acceleration(now)};
    }
    return odom;
  }

  /// Local goal: kVirtualCore flies to its formation slot on the core
  /// trajectory one horizon ahead; baselines fly the straight line to their own goal.
  void local_goal(const State& s, double now, Vec3& g, Vec3& gv) const {
    const Vec3& final_goal = goal();
    const double horizon = cfg.planning_horizon;
    gv.setZero();
    if ((final_goal - s.position).norm() <= horizon) {
      g = final_goal;
      return;
    }
    if (cfg.mode == FormationMode::kVirtualCore && core) {
      const Vec3 off = tmpl.offset(id);
      const double t_end = core->end_time();
      double t = std::max(now, core->start_time());
      const double step = 0.1;
      while (t < t_end && (core->position(t) + off - s.position).norm() < horizon) t += step;
      if (t >= t_end) {
        g = final_goal;
        return;
      }
      g = core->position(t) + off;
      gv = core->velocity(t);
      if (gv.norm() > v_alloc) gv *= v_alloc / gv.norm();
      return;
    }
    const Vec3 dir = (final_goal - s.position).normalized();
    g = s.position + horizon * dir;
    gv = dir * std::min(v_alloc, cfg.max_speed);
  }

  /// A trajectory that brakes to rest from the current state (emergency).
  std::optional<spline::UniformBSpline> stop_trajectory(const State& s, double now) const {
    const double dt = 0.1;
    const double v = s.velocity.norm();
    const double t_stop = std::max(0.3, v / cfg.max_acc);
    const int k = std::max(3, static_cast<int>(std::ceil(t_stop / dt)));
    Vec3List pts;
    for (int i = 0; i <= k; ++i) {
      const double t = std::min(i * dt, t_stop);
      const double f = t - 0.5 * t * t / t_stop;  // distance fraction of constant deceleration
      pts.push_back(s.position + s.velocity * f);
    }
    spline::FitConfig fc;
    fc.knot_span = dt;
    fc.start_time = now;
    fc.start_velocity = s.velocity;
    fc.start_acceleration = Vec3::Zero();
    fc.end_velocity = Vec3::Zero();
    fc.end_acceleration = Vec3::Zero();
    try {
      return spline::fit_waypoints(pts, fc);
    } catch (const Error&) {
      return std::nullopt;
    }
  }

  void plan_initial_core(double now, StepResult& r) {
    const double t0 = now_ms();
    formation::CoreRequest req;
    req.start = tmpl.core_start();
    req.goal = tmpl.core_goal();
    req.start_time = now;
    const formation::CorePlanResult cr = formation::plan_core(req, core_cfg);
    r.timings.core_ms += now_ms() - t0;
    if (cr.trajectory.empty()) {
      r.detail = "core planning failed";
      return;
    }
    apply_core(cr.trajectory, core_track.next_version(), id);
    r.outbox.emplace_back(comm::CoreTrajectoryMsg{id, core_track.version(), to_data(*core)});
  }

  void maybe_allocate_speed(double now) {
    if (cfg.mode != FormationMode::kVirtualCore || !cfg.speed_allocation || !traj || !core) return;
    if (std::isnan(first_plan_time) || now < first_plan_time + cfg.speed_allocation_start) return;
    if (now - last_alloc < cfg.speed_allocation_period) return;
    last_alloc = now;
    formation::SpeedAllocationInput in;
    in.now = now;
    in.trajectory = &*traj;
    in.core = core;
    in.offset = tmpl.offset(id);
    in.v_max_nominal = cfg.max_speed;
    in.v_max_current = v_alloc;
    const formation::SpeedAllocationResult a = formation::allocate_speed(in, alloc_cfg);
    if (a.status == formation::SpeedAllocationCase::kInvalidInput) return;
    if (std::abs(a.v_des - v_alloc) > 0.02 * cfg.max_speed) {
      v_alloc = a.v_des;
      ++stats.speed_allocations;
      replan_requested = true;
      replan_reason = "speed allocation";
    }
  }

  void safety_check(double now) {
    if (!traj || now - last_check < cfg.safety_check_period) return;
    last_check = now;
    const double t1 = std::min(traj->end_time(), now + 0.67 * traj->duration());
    if (opt::first_collision(*traj, *map, now, t1, 0.05)) {
      replan_requested = true;
      replan_reason = "collision ahead";
    }
  }

  StepResult step(double now) {
    StepResult r;
    const double t_start = now_ms();
    if (arrived) {
      r.status = AgentStatus::kArrived;
      return r;
    }
    if (cfg.mode == FormationMode::kVirtualCore && !core) {
      if (id == cfg.core_planner) plan_initial_core(now, r);
      if (!core) {
        r.status = AgentStatus::kWaitingForCore;
        r.timings.total_ms = now_ms() - t_start;
        return r;
      }
    }
    const State s = start_state(now);
    if ((s.position - goal()).norm() < cfg.goal_tolerance && s.velocity.norm() < 0.2 &&
        (!traj || now >= traj->end_time())) {
      arrived = true;
      r.status = AgentStatus::kArrived;
      return r;
    }
    safety_check(now);
    maybe_allocate_speed(now);
    if (!traj || now - last_replan >= cfg.replan_period) {
      if (!replan_requested) replan_reason = traj ? "periodic" : "first plan";
      replan_requested = true;
    }
    // Near the goal with a trajectory that ends there: no periodic replans.
    if (traj && replan_requested && replan_reason == "periodic" &&
        (traj->position(traj->end_time()) - goal()).norm() < 0.05 &&
        (s.position - goal()).norm() < cfg.planning_horizon * 0.5)
      replan_requested = false;
    if (replan_requested) replan(now, s, r);
    r.timings.total_ms = now_ms() - t_start;
    return r;
  }

  void replan(double now, const State& s, StepResult& r) {
    rebuild_neighbours();
    opt::PlanRequest req;
    req.start_time = now;
    req.start = s;
    local_goal(s, now, req.local_goal, req.goal_velocity);
    req.map = map;
    req.neighbours = &neighbours;
    req.max_vel = v_alloc;
    if (cfg.mode == FormationMode::kVirtualCore && core && cfg.lambda_core > 0)
      req.extra_terms.push_back(opt::WeightedTerm{cfg.lambda_core, &core_penalty});
    if (cfg.mode == FormationMode::kLaplacian && laplacian && cfg.lambda_core > 0)
      req.extra_terms.push_back(opt::WeightedTerm{cfg.lambda_core, &*laplacian});
    const double t0 = now_ms();
    opt::PlanResult pr = planner.plan(req);
    r.timings.plan_ms += now_ms() - t0;
    r.replanned = true;
    ++stats.replans;
    last_replan = now;
    replan_requested = false;
    if (pr.status != opt::PlanStatus::kFailed && !pr.trajectory.empty()) {
      traj = std::move(pr.trajectory);
      if (std::isnan(first_plan_time)) first_plan_time = now;
      r.trajectory = *traj;
      r.status = pr.status == opt::PlanStatus::kSafe ? AgentStatus::kPlanned : AgentStatus::kApproximate;
      r.outbox.emplace_back(comm::TrajectoryMsg{id, ++seq, to_data(*traj)});
      r.detail = replan_reason;
      return;
    }
    ++stats.plan_failures;
    r.detail = std::string("plan failed (") + opt::to_string(pr.reason) + "): " + pr.detail;
    // Keep the old trajectory while it is safe for a while; otherwise stop.
    const bool old_ok = traj && now < traj->end_time() &&
                        !opt::first_collision(*traj, *map, now, std::min(traj->end_time(), now + 1.0), 0.05);
    if (old_ok) {
      r.status = AgentStatus::kPlanFailed;
      replan_requested = true;  // try again next step
      replan_reason = "retry";
      last_replan = now - cfg.replan_period + 0.1;
      return;
    }
    if (auto stop = stop_trajectory(s, now)) {
      traj = std::move(*stop);
      r.trajectory = *traj;
      r.outbox.emplace_back(comm::TrajectoryMsg{id, ++seq, to_data(*traj)});
    }
    ++stats.emergency_stops;
    r.status = AgentStatus::kEmergencyStop;
    replan_requested = true;
    replan_reason = "after emergency stop";
  }
};

Agent::Agent(const AgentConfig& config, DroneId id, const map::OccupancyMap& map) {
  config.validate();
  require(id >= 0 && id < config.num_drones, "Agent.id", id, "must be in [0, num_drones)");
  impl_ = std::make_unique<Impl>(config, id, map);
}
Agent::~Agent() = default;
Agent::Agent(Agent&&) noexcept = default;
Agent& Agent::operator=(Agent&&) noexcept = default;

void Agent::on_message(const comm::Message& msg, double now) { impl_->on_message(msg, now); }

void Agent::on_odometry(const State& state, double /*now*/) {
  if (!all_finite(state)) return;
  impl_->odom = state;
  impl_->have_odom = true;
}

StepResult Agent::step(double now) {
  if (!std::isfinite(now)) {
    StepResult r;
    r.status = AgentStatus::kPlanFailed;
    r.detail = "non-finite time";
    return r;
  }
  return impl_->step(now);
}

DroneId Agent::id() const noexcept { return impl_->id; }
const AgentStats& Agent::stats() const noexcept { return impl_->stats; }
const std::optional<spline::UniformBSpline>& Agent::trajectory() const noexcept { return impl_->traj; }
const spline::UniformBSpline* Agent::core() const noexcept { return impl_->core; }
std::uint32_t Agent::core_version() const noexcept { return impl_->core_track.version(); }
double Agent::allocated_speed() const noexcept { return impl_->v_alloc; }
bool Agent::arrived() const noexcept { return impl_->arrived; }

}  // namespace vcore::agent
