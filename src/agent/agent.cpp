#include "vcore/agent/agent.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

#include "vcore/comm/validate.hpp"
#include "vcore/core/cpu_budget.hpp"
#include "vcore/core/error.hpp"
#include "vcore/core/log.hpp"
#include "vcore/formation/core_penalty.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/core_track.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/formation/laplacian_cost.hpp"
#include "vcore/formation/speed_allocation.hpp"
#include "vcore/assign/alas.hpp"
#include "vcore/obstacle/detector.hpp"
#include "vcore/opt/local_planner.hpp"
#include "vcore/search/boundary_search.hpp"
#include "vcore/spline/fit.hpp"
#include "impl.hpp"

namespace vcore::agent {

const char* to_string(FormationMode m) noexcept {
  switch (m) {
    case FormationMode::kVirtualCore: return "virtual_core";
    case FormationMode::kLaplacian: return "laplacian";
    case FormationMode::kNone: return "none";
  }
  return "?";
}

const char* to_string(Profile p) noexcept {
  switch (p) {
    case Profile::kVcore: return "vcore";
    case Profile::kPaper: return "paper";
  }
  return "?";
}

Additions additions_for(Profile p) {
  Additions a;
  if (p == Profile::kPaper)
    for (const auto& sw : addition_switches()) a.*(sw.second) = false;
  return a;
}

std::vector<std::pair<const char*, bool Additions::*>> addition_switches() {
  return {{"drop_core_term", &Additions::drop_core_term},
          {"drop_core_term_on_limits", &Additions::drop_core_term_on_limits},
          {"core_path_guides", &Additions::core_path_guides},
          {"conflict_stops", &Additions::conflict_stops},
          {"slow_core_after_unresolved", &Additions::slow_core_after_unresolved},
          {"restore_core_speed", &Additions::restore_core_speed},
          {"varied_retries", &Additions::varied_retries},
          {"escapes", &Additions::escapes},
          {"detours", &Additions::detours},
          {"budget_growth", &Additions::budget_growth},
          {"topologies", &Additions::topologies},
          {"close_gap_sigma", &Additions::close_gap_sigma},
          {"alas_at_core", &Additions::alas_at_core},
          {"round_obstacle_ends", &Additions::round_obstacle_ends},
          {"lost_link_layer", &Additions::lost_link_layer},
          {"quiet_paths", &Additions::quiet_paths},
          {"trails", &Additions::trails}};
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

opt::PlannerConfig AgentConfig::effective_planner() const {
  opt::PlannerConfig p = planner;
  p.max_vel = max_speed;
  p.max_acc = max_acc;
  if (!additions.topologies) {
    p.topology.enabled = false;
    p.retry_with_astar_guess = false;
  }
  return p;
}

formation::CoreConfig AgentConfig::effective_core() const {
  formation::CoreConfig c = core;
  c.max_acc = max_acc;
  return c;
}

formation::SpeedAllocationConfig AgentConfig::effective_allocation() const {
  formation::SpeedAllocationConfig a = allocation;
  if (!additions.close_gap_sigma) {
    a.sigma_rule = formation::SigmaRule::kPaper;
    a.within_tolerance = formation::WithinTolerance::kRestoreNominal;
  }
  return a;
}

void AgentConfig::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  require(num_drones >= 1, "AgentConfig.num_drones", num_drones, "must be >= 1");
  policy.validate();
  // The module configs as the agent uses them (with the drone's limits),
  // errors named under AgentConfig: "PlannerConfig.lambda_c" becomes
  // "AgentConfig.planner.lambda_c".
  // A field of a nested config keeps its own name (AStarConfig.resolution
  // becomes AgentConfig.planner.AStarConfig.resolution).
  auto within = [](const char* member, const char* type, auto&& check) {
    try {
      check();
    } catch (const ConfigError& e) {
      const std::string f = e.field(), what = e.what(), own = std::string(type) + ".";
      const std::string rest = f.compare(0, own.size(), own) == 0 ? f.substr(own.size()) : f;
      throw ConfigError(std::string("AgentConfig.") + member + "." + rest, what.substr(what.find(": ") + 2));
    }
  };
  if (std::isfinite(max_speed) && max_speed > 0.0 && std::isfinite(max_acc) && max_acc > 0.0) {
    within("planner", "PlannerConfig", [&] { effective_planner().validate(); });
    within("core", "CoreConfig", [&] { effective_core().validate(); });
  }
  within("allocation", "SpeedAllocationConfig", [&] { effective_allocation().validate(); });
  within("detector", "DetectorConfig", [&] { detector.validate(); });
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
  require(pos(radius_margin), "AgentConfig.radius_margin", radius_margin,
          "must be > 0 (R must be above xi_max)");
  require(nonneg(lambda_core), "AgentConfig.lambda_core", lambda_core, "must be >= 0");
  require(pos(replan_period), "AgentConfig.replan_period", replan_period, "must be > 0");
  require(pos(safety_check_period), "AgentConfig.safety_check_period", safety_check_period, "must be > 0");
  require(pos(goal_tolerance), "AgentConfig.goal_tolerance", goal_tolerance, "must be > 0");
  require(pos(conflict_distance), "AgentConfig.conflict_distance", conflict_distance, "must be > 0");
  require(pos(conflict_horizon), "AgentConfig.conflict_horizon", conflict_horizon, "must be > 0");
  require(nonneg(speed_allocation_start), "AgentConfig.speed_allocation_start", speed_allocation_start,
          "must be >= 0");
  require(pos(speed_allocation_period), "AgentConfig.speed_allocation_period", speed_allocation_period,
          "must be > 0");
  require(pos(creep_replan_period) && creep_replan_period <= replan_period, "AgentConfig.creep_replan_period",
          creep_replan_period, "must be > 0 and <= replan_period");
  require(pos(progress_timeout), "AgentConfig.progress_timeout", progress_timeout, "must be > 0");
  require(std::isfinite(plan_budget_growth_max) && plan_budget_growth_max >= 1.0, "AgentConfig.plan_budget_growth_max",
          plan_budget_growth_max, "must be >= 1");
  require(pos(detour_budget_ms), "AgentConfig.detour_budget_ms", detour_budget_ms, "must be > 0");
  require(std::isfinite(detour_avoid_radius) && detour_avoid_radius >= 0.0, "AgentConfig.detour_avoid_radius",
          detour_avoid_radius, "must be finite and >= 0");
  require(pos(detour_avoid_lifetime), "AgentConfig.detour_avoid_lifetime", detour_avoid_lifetime, "must be > 0");
  require(pos(sighting_max_age), "AgentConfig.sighting_max_age", sighting_max_age, "must be > 0");
  require(pos(sighting_horizon), "AgentConfig.sighting_horizon", sighting_horizon, "must be > 0");
  require(std::isfinite(sighting_margin) && sighting_margin >= 0.0, "AgentConfig.sighting_margin", sighting_margin,
          "must be finite and >= 0");
  require(core_planner >= 0 && core_planner < num_drones, "AgentConfig.core_planner", core_planner,
          "must be a drone id");
  require(pos(rebroadcast_period), "AgentConfig.rebroadcast_period", rebroadcast_period, "must be > 0");
  require(pos(core_relay_period), "AgentConfig.core_relay_period", core_relay_period, "must be > 0");
  require(pos(core_wait_timeout), "AgentConfig.core_wait_timeout", core_wait_timeout, "must be > 0");
  require(pos(neighbour_stale_age), "AgentConfig.neighbour_stale_age", neighbour_stale_age, "must be > 0");
  require(nonneg(stale_growth), "AgentConfig.stale_growth", stale_growth, "must be >= 0");
  require(nonneg(stale_margin_max), "AgentConfig.stale_margin_max", stale_margin_max, "must be >= 0");
  require(std::isfinite(neighbour_lost_age) && neighbour_lost_age > neighbour_stale_age,
          "AgentConfig.neighbour_lost_age", neighbour_lost_age, "must be > neighbour_stale_age");
  require(nonneg(lost_margin), "AgentConfig.lost_margin", lost_margin, "must be >= 0");
}

Agent::Impl::Impl(const AgentConfig& c, DroneId i, const map::OccupancyMap& m)
    : cfg(c),
      id(i),
      map(&m),
      tmpl(c.starts, c.goals, formation::FormationConfig{c.radius_margin, std::nullopt}),
      planner(c.effective_planner()),  // validated with the whole config (Agent::Agent)
      core_penalty(formation::CorePenaltyConfig{tmpl.radius(), false}),
      alloc_cfg(c.effective_allocation()),
      core_cfg(c.effective_core()),
      v_alloc(c.max_speed),
      detector(c.detector),
      fsm(i, make_search_config(c.policy, tmpl.radius())) {
  if (c.mode == FormationMode::kLaplacian && c.num_drones >= 2)
    laplacian.emplace(tmpl.offsets(), id);
  limits.num_drones = c.num_drones;
  comm::check_limits(limits);
  others.resize(c.num_drones);
  trail_last.assign(static_cast<std::size_t>(c.num_drones), std::nullopt);
  if (c.additions.trails)
    for (opt::AStar* a : {&detour_astar, &detour_astar_wide, &detour_astar_narrow, &detour_astar_fine})
      a->set_free_hints(&trails);
  heard.resize(c.num_drones);
  neighbour_slot.assign(static_cast<std::size_t>(c.num_drones), -1);
  trajectory_changed.assign(static_cast<std::size_t>(c.num_drones), 0);
  odom.position = c.starts[id];
  // Work buffers up front: no first-use allocation inside a solution.
  if (large_obstacles_on()) detector.reserve(m);
  planner.reserve(m);
}

search::BoundarySearchConfig Agent::Impl::make_search_config(const AgentPolicy& p, double radius) {
  search::BoundarySearchConfig b;
  b.core_guide_distance = radius;  // l_c = R (section III-C)
  b.search_timeout = p.search_lifetime;
  b.local_search_timeout = p.local_search_timeout;
  b.validate();
  return b;
}

void Agent::Impl::log_event(double now, const std::string& what) const {
  if (!log_enabled(LogLevel::kInfo)) return;
  std::ostringstream os;
  os << "t=" << now << " drone " << id << ": " << what;
  log(LogLevel::kInfo, os.str());
}

std::string Agent::Impl::fmt(const Vec3& v) {
  std::ostringstream os;
  os.precision(3);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

StepResult Agent::Impl::step(double now) {
  if (std::isnan(first_step)) first_step = now;
  // The whole step on the steady clock: the CPU clock is a system call of
  // about 1 us on a virtual machine, and most steps (100 a second per
  // drone) do far less than that.
  const double t_start = steady_ms();
  update_peers(now);
  StepResult r = step_planning(now);
  announce(now, r);
  r.timings.total_ms = steady_ms() - t_start;
  return r;
}

spline::UniformBSpline Agent::Impl::rest_at(const Vec3& p, double t0) {
  ControlPoints q(3, 4);
  q.colwise() = p;
  return spline::UniformBSpline(q, 3, 1.0, t0);
}

StepResult Agent::Impl::step_planning(double now) {
  StepResult r;
  if (arrived) {
    r.status = AgentStatus::kArrived;
    return r;
  }
  if (cfg.mode == FormationMode::kVirtualCore && !core) {
    const int rank = (id - cfg.core_planner + cfg.num_drones) % cfg.num_drones;
    if (id == cfg.core_planner) {
      plan_initial_core(now, r, 1);
    } else if (now - first_step >= cfg.core_wait_timeout + cfg.policy.core_wait_stagger * rank) {
      // Nobody has sent us a core: the core planner may be lost. Plan the
      // initial core ourselves (version 0: the core planner's wins).
      plan_initial_core(now, r, 0);
      if (core) {
        ++stats.core_timeouts;
        if (log_enabled(LogLevel::kWarn)) {
          std::ostringstream os;
          os << "t=" << now << " drone " << id << ": no core after " << now - first_step
             << " s; planned the initial core itself";
          log(LogLevel::kWarn, os.str());
        }
      }
    }
    if (!core) {
      r.status = AgentStatus::kWaitingForCore;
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
  record_trails(now);
  if (large_obstacles_on()) handle_large_obstacles(now, s, r);
  if (guide && (now > guide_until || (s.position - *guide).dot(guide_direction) > -cfg.policy.guide_pass_distance))
    guide.reset();
  track_progress(now, s, r);
  safety_check(now);
  maybe_allocate_speed(now);
  bool periodic_only = false;
  if (!traj || now - last_replan >= cfg.replan_period) {
    if (!replan_requested) {
      replan_reason = traj ? "periodic" : "first plan";
      periodic_only = traj.has_value();
    }
    replan_requested = true;
  }
  // Near the goal with a trajectory that ends there: no periodic replans.
  if (periodic_only &&
      (traj->position(traj->end_time()) - goal()).norm() < 0.05 &&
      (s.position - goal()).norm() < cfg.planner.planning_horizon * 0.5)
    replan_requested = false;
  if (replan_requested) replan(now, s, r);
  return r;
}


Agent::Agent(const AgentConfig& config, DroneId id, const map::OccupancyMap& map) {
  config.validate();
  require(id >= 0 && id < config.num_drones, "Agent.id", id, "must be in [0, num_drones)");
  impl_ = std::make_unique<Impl>(config, id, map);
}
Agent::~Agent() = default;
Agent::Agent(Agent&&) noexcept = default;
Agent& Agent::operator=(Agent&&) noexcept = default;

void Agent::on_message(const comm::Message& msg, double now) { impl_->on_message(msg, now); }

void Agent::on_sighting(const Sighting& sighting, double now) { impl_->on_sighting(sighting, now); }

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
const comm::MessageStats& Agent::message_stats() const noexcept { return impl_->msg_stats; }
const std::optional<spline::UniformBSpline>& Agent::trajectory() const noexcept { return impl_->traj; }
const spline::UniformBSpline* Agent::core() const noexcept { return impl_->core; }
std::uint32_t Agent::core_version() const noexcept { return impl_->core_track.version(); }
DroneId Agent::core_issuer() const noexcept { return impl_->core_track.issuer(); }
double Agent::allocated_speed() const noexcept { return impl_->v_alloc; }
const std::optional<Vec3>& Agent::guide_point() const noexcept { return impl_->guide; }
std::vector<Agent::Avoided> Agent::avoided(double t) const {
  std::vector<Avoided> out;
  for (const opt::Neighbour& n : impl_->neighbours) out.push_back(Avoided{n.id, n.trajectory.position(t), n.margin});
  return out;
}
bool Agent::arrived() const noexcept { return impl_->arrived; }

}  // namespace vcore::agent
