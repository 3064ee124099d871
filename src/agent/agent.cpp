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
          {"alas_at_core", &Additions::alas_at_core}};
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
  require(pos(conflict_distance), "AgentConfig.conflict_distance", conflict_distance, "must be > 0");
  require(pos(conflict_horizon), "AgentConfig.conflict_horizon", conflict_horizon, "must be > 0");
  require(nonneg(speed_allocation_start), "AgentConfig.speed_allocation_start", speed_allocation_start,
          "must be >= 0");
  require(pos(speed_allocation_period), "AgentConfig.speed_allocation_period", speed_allocation_period,
          "must be > 0");
  require(nonneg(deviation_tau), "AgentConfig.deviation_tau", deviation_tau, "must be >= 0");
  require(pos(check_horizon), "AgentConfig.check_horizon", check_horizon, "must be > 0");
  require(pos(large_obstacle_delta), "AgentConfig.large_obstacle_delta", large_obstacle_delta, "must be > 0");
  require(pos(creep_replan_period) && creep_replan_period <= replan_period, "AgentConfig.creep_replan_period",
          creep_replan_period, "must be > 0 and <= replan_period");
  require(pos(progress_timeout), "AgentConfig.progress_timeout", progress_timeout, "must be > 0");
  require(pos(plan_time_budget_ms), "AgentConfig.plan_time_budget_ms", plan_time_budget_ms, "must be > 0");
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

namespace {

// Compute timings (StepTimings) are CPU time of the calling thread where
// POSIX offers it: on a shared or loaded computer a preempted step would
// otherwise count the other processes' time as ours.
double now_ms() { return thread_cpu_ms(); }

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

  // Delivery (docs/integration.md, "Delivery"): what this drone knows of
  // each neighbour's messages, and what it re-sends.
  struct Peer {
    std::uint32_t seq = 0;        // sequence of the trajectory held
    double stamp = -std::numeric_limits<double>::infinity();  // its latest confirmation
    std::uint32_t core_version = 0;  // the core it flies on (issuer -1: none)
    DroneId core_issuer = -1;
    double last_relay = -std::numeric_limits<double>::infinity();
    double margin = 0.0;          // stale allowance [m]
    bool stale = false, lost = false;
    std::optional<Sighting> seen;  // the latest sighting (Agent::on_sighting)
    bool on_sighting = false;      // avoided on it now
  };
  std::vector<Peer> heard;
  std::vector<DroneId> relay_to;  // drones to send our core to this step
  double last_traj_sent = -std::numeric_limits<double>::infinity();
  double last_core_sent = -std::numeric_limits<double>::infinity();
  double core_since = 0.0;        // when the core held was applied
  double first_step = std::numeric_limits<double>::quiet_NaN();
  std::optional<spline::UniformBSpline> hold;  // announced while waiting for a core
  std::optional<comm::BoundaryResolvedMsg> last_resolution;  // ours, re-sent with our core
  struct PastCore {
    std::uint32_t version;
    DroneId issuer;
    spline::UniformBSpline core;
  };
  std::vector<PastCore> past_cores;  // the last 4 replaced cores
  struct SlowedCore {
    std::uint32_t version;  // the slowed core (issued by this drone)
    Vec3 collision_point;   // of the unresolved search
    Vec3 endpoint;          // the farthest endpoint known (moves on as the map grows)
    Vec3 direction;         // away from the collision point along the obstacle (unit)
    double next_check;
  };
  std::optional<SlowedCore> slowed;  // restore_core_speed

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

  // Section III: large obstacles.
  obstacle::LargeObstacleDetector detector;
  search::BoundarySearch fsm;
  double last_detect = -std::numeric_limits<double>::infinity();
  double detect_period = 0.25;   // s
  double search_cooldown_until = -std::numeric_limits<double>::infinity();
  std::optional<search::SearchAction> pending_resolution;  // waits for its core version
  std::optional<Vec3> guide;     // g_i (eq. 14)
  Vec3 guide_direction = Vec3::UnitX();
  double guide_until = 0.0;
  // Core (version, issuer) of the last replan: two drones may publish the
  // same version (both ends of a wall resolved at once); the issuer tells them apart.
  std::uint32_t planned_core_version = 0;
  DroneId planned_core_issuer = -1;
  int consecutive_failures = 0;  // plan failures in a row (retry back-off)
  // Progress toward the goal and the detour that restores it.
  double best_goal_dist = std::numeric_limits<double>::infinity();
  double best_goal_time = 0.0;
  opt::AStar detour_astar{detour_astar_config(6.0)};
  // The same search over the whole map, when the box around the drone and
  // its goal holds no way (a forest's pocket can open only far to the side).
  opt::AStar detour_astar_wide{detour_astar_config(1e4)};
  // And without the clearance: the drone may have come in through a gap
  // the clearance closes (seen better once passed).
  opt::AStar detour_astar_narrow{detour_astar_config(1e4, 0.0)};
  Vec3List detour;              // thinned path to the final goal
  std::vector<bool> detour_chord_free;  // chord k -> k+1 was free when searched
  double detour_until = -std::numeric_limits<double>::infinity();
  double last_detour_check = -std::numeric_limits<double>::infinity();
  // Where detours led the drone without progress (AgentConfig::detour_avoid_radius).
  std::vector<opt::AStar::Avoid> detour_avoid;
  std::vector<double> detour_avoid_until;

  static opt::AStarConfig detour_astar_config(double margin, double clearance = 0.15) {
    opt::AStarConfig a;
    a.resolution = 0.2;        // coarse: the detour only needs the topology
    a.margin = margin;
    a.max_expansions = 150000;
    a.unknown_is_free = true;
    a.heuristic_weight = 1.2;
    // Round before over or under, and through space the camera has seen
    // before space it has not: unknown space above and below an obstacle
    // near the drone is where the camera does not look (a forest's trunks
    // go on up), and a detour through it is closed as soon as it is seen.
    a.unknown_cost = 2.0;
    a.vertical_cost = 1.0;
    // 0.15 m beyond the inflation: the optimizer (soft clearance 0.5 m)
    // cannot fly a smooth curve through gaps the inflated map only just
    // keeps open, and a detour through one leads the drone to the same
    // failure again and again (docs/experiments.md, E3 dense).
    a.clearance = clearance;
    return a;
  }

  Impl(const AgentConfig& c, DroneId i, const map::OccupancyMap& m)
      : cfg(c),
        id(i),
        map(&m),
        tmpl(c.starts, c.goals, formation::FormationConfig{c.radius_margin, std::nullopt}),
        planner(make_planner_config(c)),
        core_penalty(formation::CorePenaltyConfig{tmpl.radius(), false}),
        v_alloc(c.max_speed),
        detector(make_detector_config(c)),
        fsm(i, make_search_config(tmpl.radius())) {
    if (c.mode == FormationMode::kLaplacian && c.num_drones >= 2)
      laplacian.emplace(tmpl.offsets(), id);
    alloc_cfg.tau = c.deviation_tau;
    alloc_cfg.check_horizon = c.check_horizon;
    if (!c.additions.close_gap_sigma) {
      alloc_cfg.sigma_rule = formation::SigmaRule::kPaper;
      alloc_cfg.within_tolerance = formation::WithinTolerance::kRestoreNominal;
    }
    alloc_cfg.validate();
    core_cfg.speed = c.core_speed;
    core_cfg.max_acc = c.max_acc;
    core_cfg.validate();
    limits.num_drones = c.num_drones;
    comm::check_limits(limits);
    others.resize(c.num_drones);
    heard.resize(c.num_drones);
    odom.position = c.starts[id];
    // Work buffers up front: no first-use allocation inside a solution.
    if (large_obstacles_on()) detector.reserve(m);
    planner.reserve(m);
  }

  static obstacle::DetectorConfig make_detector_config(const AgentConfig& c) {
    obstacle::DetectorConfig d;
    d.large_threshold = c.large_obstacle_delta;
    d.validate();
    return d;
  }

  static search::BoundarySearchConfig make_search_config(double radius) {
    search::BoundarySearchConfig b;
    b.core_guide_distance = radius;  // l_c = R (section III-C)
    b.search_timeout = 0.6;
    b.local_search_timeout = 0.3;
    b.validate();
    return b;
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
    p.time_budget_ms = c.plan_time_budget_ms;
    p.creep = c.creep;
    if (!c.additions.topologies) {
      p.topology.enabled = false;
      p.retry_with_astar_guess = false;
    }
    p.validate();
    return p;
  }

  const Vec3& goal() const { return cfg.goals[id]; }

  /// A sighting held is used for neighbour j now: fresh, and the radio
  /// gives nothing better (no trajectory, or a stale or lost one).
  bool use_sighting(int j, double now) const {
    const Peer& p = heard[j];
    return p.seen && now - p.seen->stamp <= cfg.sighting_max_age && (!others[j] || p.stale || p.lost);
  }

  /// Straight line from the sighting at its velocity over sighting_horizon
  /// (a uniform cubic reproduces a line with control points on it).
  spline::UniformBSpline sighting_line(const Sighting& si) const {
    constexpr double dt = 0.25;
    const int k = std::max(1, static_cast<int>(std::ceil(cfg.sighting_horizon / dt)));
    ControlPoints q(3, k + 3);
    for (int i = 0; i < k + 3; ++i) q.col(i) = si.position + si.velocity * ((i - 1) * dt);
    return spline::UniformBSpline(q, 3, dt, si.stamp);
  }

  void on_sighting(const Sighting& si, double now) {
    const bool ok = si.id >= 0 && si.id < cfg.num_drones && si.id != id && si.position.allFinite() &&
                    si.velocity.allFinite() && std::isfinite(si.stamp) && std::isfinite(now) && si.stamp <= now + 0.2 &&
                    !(heard[si.id].seen && si.stamp <= heard[si.id].seen->stamp);
    if (!ok) {
      ++stats.sightings_refused;
      return;
    }
    ++stats.sightings;
    heard[si.id].seen = si;
    if (heard[si.id].on_sighting) neighbours_dirty = true;  // the line moves
  }

  void rebuild_neighbours() {
    if (!neighbours_dirty) return;
    neighbours.clear();
    for (int j = 0; j < cfg.num_drones; ++j) {
      if (j == id) continue;
      if (heard[j].on_sighting) {
        neighbours.push_back(opt::Neighbour{j, sighting_line(*heard[j].seen), cfg.sighting_margin});
        continue;
      }
      if (!others[j]) continue;
      if (!heard[j].lost) {
        neighbours.push_back(opt::Neighbour{j, *others[j], heard[j].margin});
      } else if (cfg.mode == FormationMode::kVirtualCore && core) {
        // Lost, but it may still fly (a silent radio): it keeps to its slot
        // on the core it last reported (it has heard of no later one), so
        // it is avoided there, with lost_margin.
        const spline::UniformBSpline* its = core;
        for (const PastCore& pc : past_cores)
          if (pc.version == heard[j].core_version && pc.issuer == heard[j].core_issuer) its = &pc.core;
        ControlPoints q = its->control_points();
        q.colwise() += tmpl.offset(j);
        neighbours.push_back(opt::Neighbour{
            j, spline::UniformBSpline(q, its->degree(), its->knot_span(), its->start_time()), cfg.lost_margin});
      }
    }
    neighbours_dirty = false;
  }

  /// Ages of the neighbours' trajectories: stale ones get a growing margin,
  /// lost ones leave the neighbour list (both counted and logged).
  void update_peers(double now) {
    for (int j = 0; j < cfg.num_drones; ++j) {
      if (j == id || !others[j]) continue;
      Peer& p = heard[j];
      const double age = std::max(0.0, now - p.stamp);
      const bool stale = age > cfg.neighbour_stale_age;
      const bool lost = age > cfg.neighbour_lost_age;
      double margin = 0.0;
      if (stale) {
        // Quantized to 5 cm: the neighbour list is rebuilt when it moves, not every step.
        margin = std::ceil(cfg.stale_growth * (age - cfg.neighbour_stale_age) / 0.05) * 0.05;
        margin = std::min(margin, cfg.stale_margin_max);
      }
      if (stale && !p.stale) {
        ++stats.neighbours_stale;
        log_event(now, "neighbour " + std::to_string(j) + " stale (last heard " + std::to_string(age) + " s ago)");
      }
      if (lost && !p.lost) {
        ++stats.neighbours_lost;
        if (log_enabled(LogLevel::kWarn)) {
          std::ostringstream os;
          os << "t=" << now << " drone " << id << ": neighbour " << j << " lost (not heard for " << age
             << " s); flying on without it";
          log(LogLevel::kWarn, os.str());
        }
      }
      if (lost != p.lost || margin != p.margin) neighbours_dirty = true;
      p.stale = stale;
      p.lost = lost;
      p.margin = margin;
    }
    // Sightings: a neighbour switches to (or back from) its sighting line.
    for (int j = 0; j < cfg.num_drones; ++j) {
      if (j == id) continue;
      Peer& p = heard[j];
      const bool use = use_sighting(j, now);
      if (use != p.on_sighting) {
        neighbours_dirty = true;
        if (use) {
          ++stats.sighted_tracks;
          log_event(now, "neighbour " + std::to_string(j) + " avoided where it was seen");
        }
      }
      p.on_sighting = use;
    }
    rebuild_neighbours();  // current after every step (Agent::avoided)
  }

  /// (version, issuer) order of formation::CoreTrack; issuer -1 = no core.
  static bool core_key_less(std::uint32_t va, DroneId ia, std::uint32_t vb, DroneId ib) {
    if (ia < 0 || ib < 0) return ia < 0 && ib >= 0;
    return va < vb || (va == vb && ia < ib);
  }

  /// A neighbour flying on an older core than ours (or none) gets ours,
  /// addressed, once our own broadcast has had its chance.
  void maybe_relay(DroneId j, double now) {
    if (cfg.mode != FormationMode::kVirtualCore || !core) return;
    Peer& p = heard[j];
    if (!core_key_less(p.core_version, p.core_issuer, core_track.version(), core_track.issuer())) return;
    if (now - core_since < cfg.core_relay_period || now - p.last_relay < cfg.core_relay_period) return;
    p.last_relay = now;
    relay_to.push_back(j);
  }

  formation::CoreUpdateStatus apply_core(const spline::UniformBSpline& s, std::uint32_t version, DroneId issuer,
                                         double now) {
    // Ordered by (version, issuer); a stale or duplicate update never rolls back.
    const bool had = core_track.has_core();
    const std::uint32_t old_version = core_track.version();
    const DroneId old_issuer = core_track.issuer();
    std::optional<spline::UniformBSpline> old_core;  // copied only when it is about to be replaced
    if (had && core_key_less(old_version, old_issuer, version, issuer)) old_core = core_track.core();
    const formation::CoreUpdateStatus st = core_track.update(version, issuer, s);
    if (st == formation::CoreUpdateStatus::kApplied && old_core) {
      // The last few cores, for neighbours that fell silent on one of them.
      past_cores.push_back(PastCore{old_version, old_issuer, std::move(*old_core)});
      if (past_cores.size() > 4) past_cores.erase(past_cores.begin());
    }
    if (st != formation::CoreUpdateStatus::kApplied) {
      ++stats.core_updates_refused;
      return st;
    }
    core_since = now;
    core = &core_track.core();
    neighbours_dirty = true;  // lost neighbours are predicted on the core
    core_penalty.set_core(core);
    ++stats.core_updates;
    replan_requested = true;
    replan_reason = "new core";
    return st;
  }

  // Search messages are handled in step() (they may trigger map work).
  std::vector<comm::Message> inbox_search;

  bool large_obstacles_on() const {
    return cfg.mode == FormationMode::kVirtualCore && cfg.large_obstacle_handling;
  }

  void refuse(const comm::Message& msg, comm::Rejection r) {
    msg_stats.record(msg, r);
    ++stats.messages_refused;
    if (r == comm::Rejection::kStale) ++stats.messages_stale;
  }

  void on_message(const comm::Message& msg, double now) {
    const comm::Rejection rj = comm::validate(msg, limits);
    if (rj != comm::Rejection::kNone) return refuse(msg, rj);
    if (comm::sender_of(msg) == id) {
      // Our own message echoed back: well-formed, never applied.
      msg_stats.record(msg, comm::Rejection::kNone);
      ++stats.messages_refused;
      return;
    }
    try {
      if (const auto* t = std::get_if<comm::TrajectoryMsg>(&msg)) {
        Peer& p = heard[t->sender];
        // Reordered by the link: an older trajectory than the one held.
        if (others[t->sender] && t->sequence < p.seq) return refuse(msg, comm::Rejection::kStale);
        if (!others[t->sender] || t->sequence != p.seq) {
          others[t->sender] = from_data(t->spline);
          if (laplacian) laplacian->set_trajectory(t->sender, &*others[t->sender]);
          neighbours_dirty = true;
        }
        // A re-send only refreshes the age; the list changes if it had a margin.
        if (p.margin != 0.0 || p.lost) neighbours_dirty = true;
        p.seq = t->sequence;
        const double stamp = t->stamp != 0.0 ? t->stamp : t->spline.start_time;
        if (stamp > now + 0.2) ++stats.stamps_ahead;
        p.stamp = std::max(p.stamp, std::min(stamp, now));  // a stamp from our future counts as now
        p.core_version = t->core_version;
        p.core_issuer = t->core_issuer;
        if (p.lost) log_event(now, "neighbour " + std::to_string(t->sender) + " heard again");
        p.lost = p.stale = false;
        p.margin = 0.0;
        maybe_relay(t->sender, now);
      } else if (const auto* c = std::get_if<comm::CoreTrajectoryMsg>(&msg)) {
        if (cfg.mode == FormationMode::kVirtualCore &&
            apply_core(from_data(c->spline), c->version, comm::issuer_of(*c), now) ==
                formation::CoreUpdateStatus::kStale)
          return refuse(msg, comm::Rejection::kStale);
      } else if (const auto* a = std::get_if<comm::ActivationMsg>(&msg)) {
        if (large_obstacles_on()) inbox_search.emplace_back(*a);
      } else if (const auto* b = std::get_if<comm::BoundaryResolvedMsg>(&msg)) {
        if (large_obstacles_on()) inbox_search.emplace_back(*b);
      }
      msg_stats.record(msg, comm::Rejection::kNone);
      ++stats.messages_accepted;
    } catch (const Error&) {
      // validate() accepted it, but the spline constructor refused: count, drop.
      refuse(msg, comm::Rejection::kBadSize);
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
  void local_goal(const State& s, double now, Vec3& g, Vec3& gv, Vec3List& via, double horizon) const {
    const Vec3& final_goal = goal();
    gv.setZero();
    if ((final_goal - s.position).norm() <= horizon) {
      g = final_goal;
      return;
    }
    if (guide) {
      g = *guide;
      gv = guide_direction * std::min(v_alloc, cfg.core_speed);
      return;
    }
    if (!detour.empty() && now < detour_until) {
      // Follow the detour: from its point nearest to the drone, one horizon along it.
      const std::size_t k0 = nearest_detour_point(s.position);
      double acc = (detour[k0] - s.position).norm();
      std::size_t k = k0;
      while (k + 1 < detour.size() && acc + (detour[k + 1] - detour[k]).norm() < horizon) {
        acc += (detour[k + 1] - detour[k]).norm();
        ++k;
        if (k > k0) via.push_back(detour[k]);
      }
      if (!via.empty()) via.pop_back();
      g = detour[k];
      const Vec3 d = k + 1 < detour.size() ? Vec3(detour[k + 1] - detour[k]) : Vec3(final_goal - g);
      gv = d.norm() > 1e-9 ? Vec3(d.normalized() * std::min(v_alloc, cfg.max_speed)) : Vec3::Zero();
      if (k + 1 >= detour.size()) gv.setZero();
      return;
    }
    if (cfg.mode == FormationMode::kVirtualCore && core) {
      const Vec3 off = tmpl.offset(id);
      const double t_end = core->end_time();
      const double step = 0.1;
      // Start from this drone's own progress along its slot path (the core
      // time in [start, now] nearest to it): a drone held back by an
      // obstacle keeps following the (re-planned) path instead of cutting
      // straight to where the core already is.
      double t = nearest_core_time(s.position - off, now, step);
      const double t_progress = t;
      while (t < t_end && (core->position(t) + off - s.position).norm() < horizon) t += step;
      if (consecutive_failures >= 2 && cfg.additions.core_path_guides) {
        // Guide the initial guess along the core path (which was planned
        // around the large obstacle), one point per metre (counted in replan()).
        Vec3 last = s.position;
        for (double u = t_progress; u < std::min(t, t_end); u += step) {
          const Vec3 p = core->position(u);
          if ((p - last).norm() >= 1.0 && !map->is_occupied(p)) {
            via.push_back(p);
            last = p;
          }
        }
      }
      // A slot inside an obstacle: slide along the slot path to a free point.
      while (t < t_end && map->is_occupied(core->position(t) + off)) t += step;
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

  /// A trajectory to rest from the current state (emergency): along the
  /// current trajectory's path when that stops short of anything the map
  /// shows (the path curves round what the planner saw), a straight brake
  /// otherwise; of two that both run into something, the later collision.
  std::optional<spline::UniformBSpline> stop_trajectory(const State& s, double now) const {
    spline::UniformBSpline b = opt::braking_trajectory(s, now, cfg.max_acc);
    spline::UniformBSpline p;
    if (traj && now <= traj->end_time() && (traj->position(now) - s.position).norm() < 0.05)
      p = opt::stop_along(*traj, now, cfg.max_acc);
    auto hit = [&](const spline::UniformBSpline& x) {
      const auto c = opt::first_collision(x, *map, now, x.end_time(), 0.05);
      return c ? *c : std::numeric_limits<double>::infinity();
    };
    if (!p.empty() && (b.empty() || hit(p) >= hit(b))) return p;
    if (b.empty()) return std::nullopt;
    return b;
  }

  /// Escape point for a drone whose plans keep failing while it hovers: a
  /// point 1-3 m away in known free space, reachable along a free straight
  /// line, ranked by its distance to the goal; `attempt` picks a further one
  /// down the ranking each time, so no two retries ask the same question.
  std::optional<Vec3> escape_point(const State& s, int attempt) const {
    struct Cand {
      double score;
      Vec3 p;
    };
    std::vector<Cand> cands;
    const Box3 b = map->bounds();
    const double step = 0.5 * map->resolution();
    // Known free along the line; a start inside the inflation may cross it
    // first (on raw-free cells) until the line leaves it, within one
    // inflation and a cell: a line that tunnels along the inflation (through
    // a gap the inflated map has closed) is no way out.
    const double leave_within = map->inflation() + map->resolution();
    auto free_line = [&](const Vec3& a, const Vec3& c) {
      const double l = (c - a).norm();
      bool leaving = map->is_occupied(a);
      for (double u = 0.0; u <= l; u += step) {
        const Vec3 x = a + (u / std::max(l, 1e-9)) * (c - a);
        const map::CellState st = map->state(x);
        if (leaving && u <= leave_within && st == map::CellState::kOccupied &&
            map->raw_state(x) != map::CellState::kOccupied)
          continue;
        leaving = false;
        if (st != map::CellState::kFree) return false;
      }
      return true;
    };
    constexpr int kDirs = 16;
    for (double r : {1.0, 2.0, 3.0})
      for (int k = 0; k < kDirs + 2; ++k) {
        Vec3 d;
        if (k < kDirs) d = Vec3(std::cos(2.0 * M_PI * k / kDirs), std::sin(2.0 * M_PI * k / kDirs), 0.0);
        else d = Vec3(0.0, 0.0, k == kDirs ? 1.0 : -1.0);
        const Vec3 p = s.position + r * d;
        if (!b.contains(p) || p.z() < b.min().z() + 0.4 || p.z() > b.max().z() - 0.4) continue;
        // The point itself outside the inflation: a line that never leaves
        // it (straight up or down beside a trunk) is no way out.
        if (map->state(p) != map::CellState::kFree) continue;
        if (!free_line(s.position, p)) continue;
        cands.push_back({(goal() - p).norm(), p});
      }
    if (cands.empty()) return std::nullopt;
    std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& c) { return a.score < c.score; });
    return cands[static_cast<std::size_t>(attempt) % cands.size()].p;
  }

  /// The initial core (eq. 1-2) from the template. The core planner
  /// publishes version 1; a drone that plans it after core_wait_timeout
  /// publishes version 0, so the core planner's, when it is heard, wins.
  void plan_initial_core(double now, StepResult& r, std::uint32_t version) {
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
    if (apply_core(cr.trajectory, version, id, now) != formation::CoreUpdateStatus::kApplied) return;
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
    } else if (drone_conflict(now)) {
      replan_requested = true;
      replan_reason = "drone conflict ahead";
    }
  }

  /// Does the current trajectory come too close to a neighbour's soon?
  bool drone_conflict(double now) {
    if (!traj) return false;
    rebuild_neighbours();
    return opt::first_conflict(*traj, neighbours, now, now + cfg.conflict_horizon, 0.05, cfg.conflict_distance)
        .has_value();
  }

  // ---------------------------------------------------------------- section III
  search::PeerPositions peer_positions(double now) const {
    search::PeerPositions peers;
    for (int j = 0; j < cfg.num_drones; ++j)
      if (j != id && others[j] && !heard[j].lost) peers.emplace_back(j, others[j]->position(now));
    return peers;
  }

  /// The core time in [start, t_hi] (sampled every `step` down from t_hi)
  /// whose position is nearest to p.
  double nearest_core_time(const Vec3& p, double t_hi, double step) const {
    const double t0 = core->start_time();
    double best_t = std::clamp(t_hi, t0, core->end_time());
    double best_d = (core->position(best_t) - p).squaredNorm();
    // At most kMaxSamples samples (a long core is sampled coarser), counted
    // by index: the loop ends whatever the times are.
    constexpr long kMaxSamples = 20000;
    const double span = best_t - t0;
    if (!(span > 0.0) || !std::isfinite(span)) return best_t;
    if (span / step > kMaxSamples && log_enabled(LogLevel::kWarn)) {
      std::ostringstream os;
      os << "drone " << id << ": core (version " << core_track.version() << ", issuer " << core_track.issuer()
         << ") spans [" << t0 << ", " << core->end_time() << "] s; searched at " << span / kMaxSamples << " s steps";
      log(LogLevel::kWarn, os.str());
    }
    const long n = std::min(kMaxSamples, static_cast<long>(std::ceil(span / step)));
    const double h = span / static_cast<double>(std::max(1L, n));
    const double t_top = best_t;
    for (long k = 1; k <= n; ++k) {
      const double t = t_top - static_cast<double>(k) * h;
      const double d = (core->position(t) - p).squaredNorm();
      if (d < best_d) best_d = d, best_t = t;
    }
    return best_t;
  }

  /// The swarm's progress on the core: the core time in [start, now] whose
  /// position is nearest to the swarm's centroid (own odometry + the others'
  /// broadcast trajectories). Equals `now` while the swarm keeps up; earlier
  /// when it is held back (e.g. behind a wall the core passed through).
  double swarm_core_time(double now) const {
    Vec3 c = odom.position - tmpl.offset(id);
    int k = 1;
    for (int j = 0; j < cfg.num_drones; ++j)
      if (j != id && others[j] && !heard[j].lost) {
        c += others[j]->position(now) - tmpl.offset(j);
        ++k;
      }
    return nearest_core_time(c / k, now, 0.1);
  }

  /// The horizontal direction of travel past an obstacle end: toward the
  /// core's goal, perpendicular to v_d = g_c - collision point (unit; zero
  /// when the goal lies along v_d).
  Vec3 travel_past(const Vec3& g_c, const Vec3& collision_point) const {
    Vec3 v_d = g_c - collision_point;
    v_d.z() = 0.0;
    Vec3 n = tmpl.core_goal() - collision_point;
    n.z() = 0.0;
    if (v_d.norm() > 1e-6) n -= n.dot(v_d.normalized()) * v_d.normalized();
    return n.norm() > 1e-6 ? Vec3(n.normalized()) : Vec3::Zero();
  }

  /// Re-plan the core from the swarm's progress point through g_c to its goal
  /// (section III-C); `speed_factor` < 1 slows the swarm (unresolved case).
  bool replan_core_through(const Vec3& g_c, const Vec3& collision_point, double now, double speed_factor,
                           StepResult& r) {
    const Stopwatch sw;
    formation::CoreRequest req;
    const double t = swarm_core_time(now);
    req.start = core->position(t);
    // Round the obstacle's end instead of cutting its corner: besides g_c
    // (section III-C) the core passes a point level with g_c on the
    // approach side and one on the far side, up to R away along the
    // direction of travel n (perpendicular to v_d). Our addition to the
    // paper, which gives g_c alone: a straight run from the core to g_c
    // passes the end of the obstacle within a body length.
    const Vec3 n = travel_past(g_c, collision_point);
    Vec3List via;
    if (n.norm() > 0.5) {
      const double back = std::clamp((g_c - req.start).dot(n) * 0.7, 0.0, tmpl.radius());
      if (back > 0.2) via.push_back(g_c - back * n);
      via.push_back(g_c);
      via.push_back(g_c + tmpl.radius() * n);
    } else {
      via.push_back(g_c);
    }
    req.start_velocity = core->velocity(t);
    req.start_acceleration = core->acceleration(t);
    req.goal = tmpl.core_goal();
    req.via = via;
    req.start_time = now;
    formation::CoreConfig cc = core_cfg;
    cc.speed = core_cfg.speed * speed_factor;
    const formation::CorePlanResult cr = formation::plan_core(req, cc);
    const double ms = sw.cpu_ms();
    r.timings.core_ms += ms;
    r.timings.search_ms += ms;
    r.timings.search_wall_ms += sw.wall_ms();
    if (cr.trajectory.empty()) return false;
    if (log_enabled(LogLevel::kInfo))
      log_event(now, "core re-planned from " + fmt(req.start) + " through g_c " + fmt(g_c) + " (speed x" +
                       std::to_string(speed_factor) + ", " + std::to_string(ms) + " ms)");
    const std::uint32_t v = core_track.next_version();
    if (apply_core(cr.trajectory, v, id, now) != formation::CoreUpdateStatus::kApplied) return false;
    r.outbox.emplace_back(comm::CoreTrajectoryMsg{id, v, to_data(*core)});
    r.core_replanned = true;
    ++stats.core_replans;
    return true;
  }

  /// A gap is only a gap when this drone's map has the way through it free:
  /// the segment from p_b on to g_c = p_b + R v_d (section III-C) must not
  /// cross an occupied cell (a partly seen wall can look open at p_b).
  bool detour_free(const Vec3& collision_point, const Vec3& p_b) const {
    // Raw cells: p_b lies within the inflation of the obstacle's end.
    auto occupied = [&](const Vec3& p) { return map->raw_state(p) == map::CellState::kOccupied; };
    Vec3 vd = p_b - collision_point;
    vd.z() = 0.0;
    if (!(vd.norm() > 1e-9)) return !occupied(p_b);
    vd.normalize();
    const double step = 0.5 * map->resolution();
    for (double u = 0.0; u <= tmpl.radius(); u += step)
      if (occupied(p_b + u * vd)) return false;
    return true;
  }

  /// ALAS guide point g_i around g_c (eq. 11-14) on the current core.
  void set_guide(const Vec3& g_c, double now, StepResult& r) {
    const Stopwatch sw;
    const double t_c = nearest_core_time(g_c, core->end_time(), 0.05);
    const Vec3 centre = core->position(t_c);
    // Ours: positions now; the paper (eq. 11): p_i(t_c) on the trajectories.
    const bool ours = cfg.additions.alas_at_core;
    auto on = [&](const spline::UniformBSpline& tr) {
      return tr.position(std::clamp(ours ? now : t_c, tr.start_time(), tr.end_time()));
    };
    Vec3List positions, slots;
    for (int j = 0; j < cfg.num_drones; ++j) {
      slots.push_back(centre + tmpl.offset(j));
      if (j == id) positions.push_back(ours || !traj ? odom.position : on(*traj));
      else if (others[j] && !heard[j].lost) positions.push_back(on(*others[j]));
      else positions.push_back(tmpl.starts()[j] + (odom.position - tmpl.starts()[id]));
    }
    assign::AlasConfig ac;
    if (ours) ac.s_max = 1.0;    // never spread wider than the formation
    ac.min_separation = 1.0;     // m between guide points
    const assign::AlasResult res = assign::alas(positions, slots, ac);
    ++stats.guides;
    const int slot = res.assignment.empty() ? id : res.assignment[id];
    // Ours: the guide formation centred on the core at g_c, g_i = c + s *
    // offset_phi(i); the paper: g_i = s S_phi(i) + d as ALAS returns it.
    if (ours || res.guide_points.size() != static_cast<std::size_t>(cfg.num_drones))
      guide = centre + res.scale * tmpl.offset(slot);
    else
      guide = res.guide_points[static_cast<std::size_t>(id)];
    Vec3 dir = core->velocity(t_c);
    if (dir.norm() < 1e-6) dir = (tmpl.core_goal() - centre);
    guide_direction = dir.norm() > 1e-9 ? Vec3(dir.normalized()) : Vec3::UnitX();
    guide_until = t_c + 3.0;
    if (log_enabled(LogLevel::kInfo))
      log_event(now, "guide point " + fmt(*guide) + " (slot " + std::to_string(slot) + ", s " +
                       std::to_string(res.scale) + ")");
    replan_requested = true;
    replan_reason = "guide point";
    const double ms = sw.cpu_ms(), wall = sw.wall_ms();
    r.timings.search_ms += ms;
    r.timings.alas_ms += ms;
    r.timings.search_wall_ms += wall;
    r.timings.alas_wall_ms += wall;
  }

  void log_event(double now, const std::string& what) const {
    if (!log_enabled(LogLevel::kInfo)) return;
    std::ostringstream os;
    os << "t=" << now << " drone " << id << ": " << what;
    log(LogLevel::kInfo, os.str());
  }

  static std::string fmt(const Vec3& v) {
    std::ostringstream os;
    os.precision(3);
    os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
    return os.str();
  }

  void process(const search::SearchOutput& out, double now, const State& s, StepResult& r, int depth = 0) {
    if (log_enabled(LogLevel::kInfo) && (out.event != search::SearchEvent::kNone || out.action.kind != search::ActionKind::kNone))
      log_event(now, std::string("search event ") + search::to_string(out.event) + ", action " +
                         search::to_string(out.action.kind) + ", state " + search::to_string(fsm.state()));
    for (const auto& a : out.activations) r.outbox.emplace_back(a);
    if (out.broadcast) {
      r.outbox.emplace_back(*out.broadcast);
      last_resolution = *out.broadcast;  // re-sent with our core (announce)
    }
    const search::SearchAction& a = out.action;
    switch (a.kind) {
      case search::ActionKind::kNone: break;
      case search::ActionKind::kSearchLocal: {
        const Stopwatch sw;
        const obstacle::BoundaryPointResult bp = detector.find_boundary_point(*map, a.endpoint, a.direction);
        search::LocalSearchResult lr;
        lr.found = bp.found && detour_free(a.collision_point, bp.boundary_point);
        lr.boundary_point = bp.boundary_point;
        lr.principal_direction = bp.principal_direction;
        lr.endpoint = bp.endpoint;
        lr.has_endpoint = bp.obstacle_seen;
        r.timings.search_ms += sw.cpu_ms();
        r.timings.search_wall_ms += sw.wall_ms();
        if (log_enabled(LogLevel::kInfo))
          log_event(now, std::string("local boundary search: ") +
                             (lr.found ? "gap at " + fmt(lr.boundary_point) : std::string("no gap")) + " (" +
                             std::to_string(sw.cpu_ms()) + " ms)");
        if (depth < 4) process(fsm.on_local_result(now, lr, s.position, peer_positions(now)), now, s, r, depth + 1);
        break;
      }
      case search::ActionKind::kReplanCore: {
        if (replan_core_through(a.core_guide_point, a.collision_point, now, 1.0, r)) {
          if (depth < 4) process(fsm.on_core_replanned(now, core_track.version()), now, s, r, depth + 1);
          set_guide(a.core_guide_point, now, r);
        }
        search_cooldown_until = now + 1.0;
        break;
      }
      case search::ActionKind::kApplyResolution:
        pending_resolution = a;
        search_cooldown_until = now + 1.0;
        break;
      case search::ActionKind::kUseFarthestEndpoint: {
        // Nobody found the end: aim past the farthest endpoint, and slow the
        // swarm down by slowing its core (speed allocation follows).
        const Vec3 away = a.endpoint - a.collision_point;
        const Vec3 g_c = a.endpoint + tmpl.radius() * (away.norm() > 1e-9 ? Vec3(away.normalized()) : Vec3::Zero());
        ++stats.unresolved_searches;
        const double slow = cfg.additions.slow_core_after_unresolved ? 0.6 : 1.0;
        if (replan_core_through(g_c, a.collision_point, now, slow, r)) {
          set_guide(g_c, now, r);
          const Vec3 along(away.x(), away.y(), 0.0);
          if (slow < 1.0 && along.norm() > 1e-9)
            slowed = SlowedCore{core_track.version(), a.collision_point, a.endpoint, along.normalized(),
                                now + detect_period};
        }
        search_cooldown_until = now + 1.0;
        break;
      }
    }
  }

  /// restore_core_speed: after an unresolved search the paper's drones
  /// "continuously search for guide points using the updated map"
  /// (section III-B, last paragraph). The drone that slowed the core looks
  /// for the obstacle's end again every detect_period while no search runs:
  /// the local step of the boundary search at the farthest endpoint, which
  /// follows the obstacle on the grown map (the endpoint moves on with it).
  /// Once free neighbours show the end, the core is re-planned at full
  /// speed through the real guide point g_c = p_b + R v_d, as a resolved
  /// search would have done. (An earlier attempt re-planned straight to the
  /// goal once the swarm reached g_c: it cut the corner of E5's wall and
  /// lost a third of its trials.)
  void restore_core_speed(double now, StepResult& r) {
    if (!slowed || now < slowed->next_check) return;
    if (!cfg.additions.restore_core_speed || core_track.version() != slowed->version || core_track.issuer() != id) {
      slowed.reset();  // re-planned since (by anyone): nothing of ours to restore
      return;
    }
    slowed->next_check = now + detect_period;
    const Stopwatch sw;
    const obstacle::BoundaryPointResult bp = detector.find_boundary_point(*map, slowed->endpoint, slowed->direction);
    const bool found = bp.found && detour_free(slowed->collision_point, bp.boundary_point);
    if (!found && bp.obstacle_seen && (bp.endpoint - slowed->endpoint).dot(slowed->direction) > 0.0)
      slowed->endpoint = bp.endpoint;  // the obstacle goes on: follow it
    r.timings.search_ms += sw.cpu_ms();
    r.timings.search_wall_ms += sw.wall_ms();
    if (!found) return;
    Vec3 vd = bp.boundary_point - slowed->collision_point;
    vd.z() = 0.0;
    vd = vd.norm() > 1e-9 ? Vec3(vd.normalized()) : slowed->direction;
    const Vec3 g_c = bp.boundary_point + fsm.config().core_guide_distance * vd;
    const Vec3 collision_point = slowed->collision_point;
    slowed.reset();
    if (!replan_core_through(g_c, collision_point, now, 1.0, r)) return;
    ++stats.core_speed_restores;
    set_guide(g_c, now, r);
    if (log_enabled(LogLevel::kInfo)) log_event(now, "core speed restored: the obstacle ends at " + fmt(bp.boundary_point));
  }

  void handle_large_obstacles(double now, const State& s, StepResult& r) {
    const search::PeerPositions peers = peer_positions(now);
    for (const auto& m : inbox_search) {
      if (const auto* a = std::get_if<comm::ActivationMsg>(&m)) process(fsm.on_activation(*a, now), now, s, r);
      else if (const auto* b = std::get_if<comm::BoundaryResolvedMsg>(&m)) process(fsm.on_resolved(*b, now), now, s, r);
    }
    inbox_search.clear();
    process(fsm.tick(now, s.position, peers), now, s, r);
    if (pending_resolution && core_track.version() >= pending_resolution->core_version) {
      set_guide(pending_resolution->core_guide_point, now, r);
      pending_resolution.reset();
    }
    if (fsm.state() != search::SearchState::kWaiting || now < search_cooldown_until) return;
    restore_core_speed(now, r);
    if (now - last_detect < detect_period) return;
    last_detect = now;
    const Stopwatch sw;
    const obstacle::DetectionResult det = detector.detect(*map, *core, swarm_core_time(now));
    const double det_ms = sw.cpu_ms(), det_wall_ms = sw.wall_ms();
    r.timings.detection_ms += det_ms;
    if (det.status != obstacle::DetectionStatus::kLargeObstacle) return;
    if (log_enabled(LogLevel::kInfo))
      log_event(now, "large obstacle at " + fmt(det.collision_point) + ", endpoints " + fmt(det.obstacle.endpoint1) +
                       " " + fmt(det.obstacle.endpoint2) + " (" + std::to_string(det_ms) + " ms)");
    search::LargeObstacleReport rep;
    rep.collision_point = det.collision_point;
    rep.endpoint1 = det.obstacle.endpoint1;
    rep.endpoint2 = det.obstacle.endpoint2;
    rep.principal_direction = det.obstacle.principal_direction;
    const search::SearchOutput out = fsm.initiate(now, rep, s.position, peers);
    if (out.event == search::SearchEvent::kInitiated) {
      r.large_obstacle_declared = true;
      r.timings.search_ms += det_ms;
      r.timings.search_wall_ms += det_wall_ms;
      ++stats.large_obstacles;
    }
    process(out, now, s, r);
  }

  StepResult step(double now) {
    if (std::isnan(first_step)) first_step = now;
    update_peers(now);
    StepResult r = step_planning(now);
    const double t0 = now_ms();
    announce(now, r);
    r.timings.total_ms += now_ms() - t0;
    return r;
  }

  /// A rest trajectory at p from t0 (what a drone waiting for its core announces).
  static spline::UniformBSpline rest_at(const Vec3& p, double t0) {
    ControlPoints q(3, 4);
    q.colwise() = p;
    return spline::UniformBSpline(q, 3, 1.0, t0);
  }

  /// Stamp what this step sends, and add the re-sends of the delivery
  /// protocol (docs/integration.md, "Delivery").
  void announce(double now, StepResult& r) {
    const bool with_core = cfg.mode == FormationMode::kVirtualCore && core;
    auto stamp_traj = [&](comm::TrajectoryMsg& t) {
      t.stamp = now;
      t.core_version = with_core ? core_track.version() : 0u;
      t.core_issuer = with_core ? core_track.issuer() : -1;
      last_traj_sent = now;
    };
    for (auto& m : r.outbox) {
      if (auto* t = std::get_if<comm::TrajectoryMsg>(&m)) stamp_traj(*t);
      else if (auto* c = std::get_if<comm::CoreTrajectoryMsg>(&m)) {
        c->stamp = now;
        if (c->receiver == comm::kBroadcast) last_core_sent = now;
      }
    }
    if (cfg.mode == FormationMode::kVirtualCore && !core && !traj) {
      // Waiting for a core: say where we hold (the others avoid us, and a
      // drone that has the core sees that we lack it and relays it).
      if (now - last_traj_sent >= 0.5 * cfg.rebroadcast_period) {
        if (!hold || (hold->position(hold->start_time()) - odom.position).norm() > 0.05) {
          hold = rest_at(odom.position, now);
          ++seq;
        }
        comm::TrajectoryMsg t{id, seq, to_data(*hold)};
        stamp_traj(t);
        r.outbox.emplace_back(std::move(t));
        ++stats.trajectory_resends;
      }
    } else if (traj && now - last_traj_sent >= cfg.rebroadcast_period) {
      comm::TrajectoryMsg t{id, seq, to_data(*traj)};
      stamp_traj(t);
      r.outbox.emplace_back(std::move(t));
      ++stats.trajectory_resends;
    }
    if (!with_core) return;
    auto core_msg = [&](DroneId to) {
      comm::CoreTrajectoryMsg c{id, core_track.version(), to_data(*core)};
      c.issuer = core_track.issuer();
      c.receiver = to;
      c.stamp = now;
      r.outbox.emplace_back(std::move(c));
      // The resolution that made this core goes with it while it is fresh.
      if (last_resolution && last_resolution->core_version == core_track.version() &&
          core_track.issuer() == id && now < last_resolution->resolution_time + 3.0 * cfg.rebroadcast_period)
        r.outbox.emplace_back(*last_resolution);
    };
    if (core_track.issuer() == id && now - last_core_sent >= cfg.rebroadcast_period) {
      core_msg(comm::kBroadcast);
      last_core_sent = now;
      ++stats.core_resends;
    }
    for (DroneId j : relay_to) {
      core_msg(j);
      ++stats.core_relays;
    }
    relay_to.clear();
  }

  StepResult step_planning(double now) {
    StepResult r;
    const double t_start = now_ms();
    if (arrived) {
      r.status = AgentStatus::kArrived;
      return r;
    }
    if (cfg.mode == FormationMode::kVirtualCore && !core) {
      const int rank = (id - cfg.core_planner + cfg.num_drones) % cfg.num_drones;
      if (id == cfg.core_planner) {
        plan_initial_core(now, r, 1);
      } else if (now - first_step >= cfg.core_wait_timeout + 0.25 * rank) {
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
    if (large_obstacles_on()) handle_large_obstacles(now, s, r);
    if (guide && (now > guide_until || (s.position - *guide).dot(guide_direction) > -0.5)) guide.reset();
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
        (s.position - goal()).norm() < cfg.planning_horizon * 0.5)
      replan_requested = false;
    if (replan_requested) replan(now, s, r);
    r.timings.total_ms = now_ms() - t_start;
    return r;
  }

  /// The straight segment a -> b is free on the (inflated) map, sampled
  /// every half cell; unknown space counts as free, as for the detour search.
  bool chord_free(const Vec3& a, const Vec3& b) const {
    const double l = (b - a).norm();
    const double step = 0.5 * map->resolution();
    for (double u = 0.0; u <= l + 1e-9; u += step)
      if (map->is_occupied(a + (l > 1e-9 ? u / l : 0.0) * (b - a))) return false;
    return true;
  }

  /// Index of the detour point nearest to p (detour not empty).
  std::size_t nearest_detour_point(const Vec3& p) const {
    std::size_t k0 = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < detour.size(); ++k)
      if ((detour[k] - p).squaredNorm() < best) {
        best = (detour[k] - p).squaredNorm();
        k0 = k;
      }
    return k0;
  }

  /// A drone that has not come 0.5 m closer to its goal for
  /// progress_timeout searches a detour to the goal on its own map and
  /// follows it (for 2 progress timeouts, or until it makes progress again).
  void track_progress(double now, const State& s, StepResult& r) {
    if (!cfg.additions.detours) return;
    const double d = (goal() - s.position).norm();
    if (!std::isfinite(best_goal_dist) || d < best_goal_dist - 0.5) {
      best_goal_dist = d;
      best_goal_time = now;
      return;
    }
    // A detour laid through unknown space that the map now shows blocked
    // ahead (within a horizon) is searched again at once, not after the timeout.
    bool blocked_ahead = false;
    if (!detour.empty() && now < detour_until && now - last_detour_check >= 0.5) {
      last_detour_check = now;
      const std::size_t k0 = nearest_detour_point(s.position);
      double acc = 0.0;
      for (std::size_t k = k0; k + 1 < detour.size() && acc < cfg.planning_horizon && !blocked_ahead; ++k) {
        blocked_ahead = detour_chord_free[k] && !chord_free(detour[k], detour[k + 1]);
        acc += (detour[k + 1] - detour[k]).norm();
      }
    }
    if (!blocked_ahead && (now - best_goal_time < cfg.progress_timeout || guide)) return;
    best_goal_time = now;  // at most one search per timeout
    best_goal_dist = d;
    if (!blocked_ahead && !detour.empty() && now < detour_until) avoid_stuck_passage(now, s.position);
    if (search_detour(now, s, r)) ++stats.detours;
  }

  /// Searches the detour to the goal on this drone's map (coarse A*, the
  /// box first, then the whole map, then without the clearance) and adopts
  /// it, and asks for a replan; false when there is none.
  bool search_detour(double now, const State& s, StepResult& r) {
    for (std::size_t k = detour_avoid.size(); k-- > 0;)
      if (detour_avoid_until[k] <= now) {
        detour_avoid.erase(detour_avoid.begin() + static_cast<std::ptrdiff_t>(k));
        detour_avoid_until.erase(detour_avoid_until.begin() + static_cast<std::ptrdiff_t>(k));
      }
    const double t0 = now_ms();
    const CpuBudget budget(cfg.detour_budget_ms);
    Vec3List path;
    // Inside the altitude band the plans keep, and its soft margin: a
    // detour along the floor or the ceiling leads where the camera has not
    // looked (a trunk's foot) and where no plan may go.
    double z_lo, z_hi;
    opt::altitude_band(*map, planner.config(), z_lo, z_hi);
    z_lo += planner.config().altitude_margin;
    z_hi -= planner.config().altitude_margin;
    if (z_lo > z_hi) z_lo = z_hi = 0.5 * (z_lo + z_hi);
    const double cell = detour_astar.config().resolution;  // start and goal inside
    z_lo = std::min({z_lo, s.position.z() - cell, goal().z() - cell});
    z_hi = std::max({z_hi, s.position.z() + cell, goal().z() + cell});
    auto search = [&] {
      opt::AStarStatus st = opt::AStarStatus::kNoPath;
      for (opt::AStar* a : {&detour_astar, &detour_astar_wide, &detour_astar_narrow}) {
        a->set_budget(&budget);
        a->set_altitude_band(z_lo, z_hi);
        a->set_avoid(&detour_avoid);
        st = a->search(*map, s.position, goal(), path);
        a->set_avoid(nullptr);
        a->set_budget(nullptr);
        if (st != opt::AStarStatus::kNoPath) break;
      }
      return st;
    };
    opt::AStarStatus st = search();
    if (st == opt::AStarStatus::kNoPath && !detour_avoid.empty()) {
      // The places avoided closed every way: forget them, search again.
      if (log_enabled(LogLevel::kInfo))
        log_event(now, "no detour past " + std::to_string(detour_avoid.size()) + " avoided place(s): forgotten");
      detour_avoid.clear();
      detour_avoid_until.clear();
      st = search();
    }
    r.timings.detour_ms += now_ms() - t0;
    if (st != opt::AStarStatus::kFound || path.size() < 2) {
      if (log_enabled(LogLevel::kInfo)) log_event(now, std::string("no detour to the goal: ") + opt::to_string(st));
      return false;
    }
    detour.clear();
    detour.push_back(path.front());
    for (std::size_t k = 1; k + 1 < path.size(); ++k)
      if ((path[k] - detour.back()).norm() >= 0.6) detour.push_back(path[k]);
    detour.push_back(path.back());
    // Which chords were free when searched (the coarse search may graze the
    // inflation between its cells): only those count as blocked later.
    detour_chord_free.assign(detour.size(), false);
    for (std::size_t k = 0; k + 1 < detour.size(); ++k) detour_chord_free[k] = chord_free(detour[k], detour[k + 1]);
    detour_until = now + 2.0 * cfg.progress_timeout;
    replan_requested = true;
    replan_reason = "detour after no progress";
    if (log_enabled(LogLevel::kInfo)) {
      double len = 0.0;
      for (std::size_t k = 1; k < detour.size(); ++k) len += (detour[k] - detour[k - 1]).norm();
      log_event(now, "detour of " + std::to_string(detour.size()) + " points, " + std::to_string(len) + " m to the goal");
    }
    return true;
  }

  /// The drone followed a detour and made no progress: keep the next
  /// detour searches out of the passage it could not pass, a column of
  /// detour_avoid_radius round the detour about a metre ahead (never over
  /// the drone itself or its goal).
  void avoid_stuck_passage(double now, const Vec3& p) {
    const double r = cfg.detour_avoid_radius;
    if (r <= 0.0 || detour.size() < 2) return;
    std::size_t k = nearest_detour_point(p);
    double acc = 0.0;
    while (k + 1 < detour.size() && (acc < 1.0 || (detour[k] - p).head<2>().norm() < r + 0.3)) {
      acc += (detour[k + 1] - detour[k]).norm();
      ++k;
    }
    const Vec3& c = detour[k];
    if ((c - p).head<2>().norm() < r + 0.3 || (c - goal()).head<2>().norm() < r + 0.5) return;
    constexpr std::size_t kMaxAvoid = 16;
    if (detour_avoid.size() >= kMaxAvoid) {
      detour_avoid.erase(detour_avoid.begin());
      detour_avoid_until.erase(detour_avoid_until.begin());
    }
    detour_avoid.push_back(opt::AStar::Avoid{c, r});
    detour_avoid_until.push_back(now + cfg.detour_avoid_lifetime);
    ++stats.detour_avoids;
    if (log_enabled(LogLevel::kInfo)) log_event(now, "no progress on the detour: avoiding " + fmt(c));
  }

  /// Retry after 0.1 s, doubling with every further failure up to the
  /// replan period (a drone stuck in a dead end must not burn the CPU).
  double retry_delay() const {
    return std::min(cfg.replan_period, 0.1 * std::pow(2.0, std::max(0, consecutive_failures - 1)));
  }

  void replan(double now, const State& s, StepResult& r) {
    rebuild_neighbours();
    opt::PlanRequest req;
    req.start_time = now;
    req.start = s;
    // Never the same failure twice: every retry changes the problem. The
    // planner starts at another topology (attempt), the horizon shortens
    // (1, 0.6, 0.35 of it, then round again), and a drone that hovers after
    // three failures flies to an escape point in known free space first.
    const bool vary = cfg.additions.varied_retries && consecutive_failures > 0;
    if (vary) ++stats.varied_retries;
    req.attempt = vary ? consecutive_failures : 0;
    static constexpr double kHorizonScale[3] = {1.0, 0.6, 0.35};
    const double horizon = cfg.planning_horizon * kHorizonScale[vary ? consecutive_failures % 3 : 0];
    local_goal(s, now, req.local_goal, req.goal_velocity, req.via_points, horizon);
    bool escaping = false;
    if (cfg.additions.escapes && consecutive_failures >= 3 && s.velocity.norm() < 0.1 &&
        (goal() - s.position).norm() > horizon) {
      if (const auto e = escape_point(s, consecutive_failures - 3)) {
        req.local_goal = *e;
        req.goal_velocity.setZero();
        req.via_points.clear();
        escaping = true;
        ++stats.escapes;
        replan_reason = "escape from a stall";
      }
    }
    req.map = map;
    req.neighbours = &neighbours;
    // A lowered limit is reached by braking within a_max: a plan cannot start
    // above its own v_max (per axis), so step down by what one knot span of
    // braking allows and let the next replan continue.
    const double v_axis = s.velocity.cwiseAbs().maxCoeff();
    req.max_vel = std::max(v_alloc, v_axis - 0.4 * cfg.max_acc * 0.3);
    if (req.max_vel > v_alloc + 1e-9) {
      replan_requested = true;
      replan_reason = "braking to the allocated speed";
    }
    // A drone that failed twice in a row plans without J_v until it has a
    // plan again: the core pulls it toward a slot the obstacle blocks.
    if (cfg.mode == FormationMode::kVirtualCore && core && cfg.lambda_core > 0) {
      const bool on_detour = now < detour_until && !detour.empty();
      if (!cfg.additions.drop_core_term || (consecutive_failures < 2 && !escaping && !on_detour))
        req.extra_terms.push_back(opt::WeightedTerm{cfg.lambda_core, &core_penalty});
      else
        ++stats.core_term_dropped;
      if (cfg.additions.core_path_guides && !req.via_points.empty() && consecutive_failures >= 2 && !escaping &&
          !guide && !on_detour)
        ++stats.core_path_guides;
    }
    if (cfg.mode == FormationMode::kLaplacian && laplacian && cfg.lambda_core > 0 && !escaping)
      req.extra_terms.push_back(opt::WeightedTerm{cfg.lambda_core, &*laplacian});
    // A drone whose plans keep failing (braking or hovering) has time to
    // think: the budget doubles with every failure in a row, up to
    // plan_budget_growth_max times the nominal one.
    const double growth = cfg.additions.budget_growth
                              ? std::min(cfg.plan_budget_growth_max, std::pow(2.0, std::min(consecutive_failures, 10)))
                              : 1.0;
    if (growth > 1.0) ++stats.grown_budgets;
    const double budget = cfg.plan_time_budget_ms * growth;
    req.time_budget_ms = budget;
    const Stopwatch sw;
    opt::PlanResult pr = planner.plan(req);
    const double budget_left = budget - pr.cpu_ms;
    if (cfg.additions.drop_core_term_on_limits && pr.status == opt::PlanStatus::kFailed &&
        pr.reason == opt::PlanFailure::kLimitsExceeded && !req.extra_terms.empty() && budget_left > 0.0) {
      // The formation term asks for more than this drone can fly (a slow
      // drone behind its slot): fly the feasible plan toward the slot and
      // let the speed allocation close the gap. One budget for both plans.
      req.extra_terms.clear();
      ++stats.core_term_dropped_limits;
      req.time_budget_ms = budget_left;
      pr = planner.plan(req);
    }
    r.timings.plan_ms += sw.cpu_ms();
    r.timings.plan_wall_ms += sw.wall_ms();
    if (r.timings.plan_ms > budget + 1.0 && log_enabled(LogLevel::kWarn)) {
      std::ostringstream os;
      os << "t=" << now << " drone " << id << ": replan took " << r.timings.plan_ms << " ms CPU (budget "
         << budget << "): planner cpu " << pr.cpu_ms << " guess " << pr.guess_ms << " solve "
         << pr.solve_ms << " check " << pr.check_ms << " (front end " << pr.front_end_ms << ") ms, " << pr.guesses << " guesses, " << pr.solves
         << " solves, " << pr.rebounds << " rebounds";
      log(LogLevel::kWarn, os.str());
    }
    r.replanned = true;
    ++stats.replans;
    last_replan = now;
    const bool braking = req.max_vel > v_alloc + 1e-9;
    replan_requested = false;
    if (braking) last_replan = now - cfg.replan_period + 0.2;  // next step down in 0.2 s
    if (pr.status != opt::PlanStatus::kFailed && !pr.trajectory.empty()) {
      consecutive_failures = 0;
      if (pr.guess != 0 && !pr.crept) ++stats.other_topologies;
      if (pr.crept) {
        ++stats.creeps;
        last_replan = now - cfg.replan_period + cfg.creep_replan_period;
      }
      traj = std::move(pr.trajectory);
      if (std::isnan(first_plan_time)) first_plan_time = now;
      r.trajectory = *traj;
      r.status = pr.status == opt::PlanStatus::kSafe ? AgentStatus::kPlanned : AgentStatus::kApproximate;
      r.outbox.emplace_back(comm::TrajectoryMsg{id, ++seq, to_data(*traj)});
      r.detail = replan_reason;
      if (core && (core_track.version() != planned_core_version || core_track.issuer() != planned_core_issuer)) {
        r.replanned_on_new_core = true;
        planned_core_version = core_track.version();
        planned_core_issuer = core_track.issuer();
      }
      return;
    }
    ++stats.plan_failures;
    ++consecutive_failures;
    r.detail = std::string("plan failed (") + opt::to_string(pr.reason) + "): " + pr.detail;
    if (log_enabled(LogLevel::kDebug)) {
      std::ostringstream os;
      os << "t=" << now << " drone " << id << " at " << s.position.transpose() << " goal "
         << req.local_goal.transpose() << ": " << r.detail;
      log(LogLevel::kDebug, os.str());
    }
    // Keep the old trajectory while it is safe for a while; otherwise stop.
    const bool old_free = traj && now < traj->end_time() &&
                          !opt::first_collision(*traj, *map, now, std::min(traj->end_time(), now + 1.0), 0.05);
    const bool old_ok = old_free && (!cfg.additions.conflict_stops || !drone_conflict(now));
    if (old_free && !old_ok) ++stats.conflict_stops;
    if (old_ok) {
      r.status = AgentStatus::kPlanFailed;
      last_replan = now - cfg.replan_period + retry_delay();
      return;
    }
    if (auto stop = stop_trajectory(s, now)) {
      traj = std::move(*stop);
      r.trajectory = *traj;
      r.outbox.emplace_back(comm::TrajectoryMsg{id, ++seq, to_data(*traj)});
    }
    ++stats.emergency_stops;
    r.status = AgentStatus::kEmergencyStop;
    last_replan = now - cfg.replan_period + retry_delay();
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
