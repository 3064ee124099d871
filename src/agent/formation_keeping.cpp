/// @file formation_keeping.cpp
/// Agent::Impl, formation keeping (section II): the start state and local
/// goal on the core, dynamic maximum speed allocation (eq. 9-10), the initial
/// core (eq. 1-2) and the local replan with the virtual-core term J_v.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "impl.hpp"
#include "layer_rule.hpp"

namespace vcore::agent {

State Agent::Impl::start_state(double now) const {
  if (traj && now <= traj->end_time() && have_odom &&
      (traj->position(now) - odom.position).norm() < cfg.policy.hand_over_distance) {
    return State{traj->position(now), traj->velocity(now), traj->acceleration(now)};
  }
  return odom;
}

void Agent::Impl::local_goal(const State& s, double now, Vec3& g, Vec3& gv, Vec3List& via, double horizon) const {
  const Vec3& final_goal = goal();
  gv.setZero();
  if ((final_goal - s.position).norm() <= horizon) {
    g = final_goal;
    return;
  }
  if (guide) {
    g = *guide;
    gv = guide_direction * std::min(v_alloc, cfg.core.speed);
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

void Agent::Impl::plan_initial_core(double now, StepResult& r, std::uint32_t version) {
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

void Agent::Impl::maybe_allocate_speed(double now) {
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
  if (std::abs(a.v_des - v_alloc) > cfg.policy.allocation_hysteresis * cfg.max_speed) {
    v_alloc = a.v_des;
    ++stats.speed_allocations;
    replan_requested = true;
    replan_reason = "speed allocation";
  }
}

void Agent::Impl::replan(double now, const State& s, StepResult& r) {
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
  const double horizon = cfg.planner.planning_horizon * kHorizonScale[vary ? consecutive_failures % 3 : 0];
  local_goal(s, now, req.local_goal, req.goal_velocity, req.via_points, horizon);
  bool escaping = false;
  // A drone whose plans keep failing at rest may be on the inflation's
  // edge, the map having closed in around it: its plans may cross the
  // inflated band on the way out (opt::PlanRequest::leave_edge).
  req.leave_edge = cfg.additions.escapes && consecutive_failures >= cfg.policy.escape_after && s.velocity.norm() < 0.1;
  // A drone that hears nobody climbs to its layer (below) rather than
  // escaping at the formation's altitude among drones it cannot hear.
  const bool lonely = hears_nobody && cfg.additions.lost_link_layer && cfg.additions.quiet_paths;
  if (cfg.additions.escapes && !lonely && consecutive_failures >= cfg.policy.escape_after && s.velocity.norm() < 0.1 &&
      (goal() - s.position).norm() > horizon) {
    if (const auto e = escape_point(s, consecutive_failures - cfg.policy.escape_after, now)) {
      req.local_goal = *e;
      req.goal_velocity.setZero();
      req.via_points.clear();
      escaping = true;
      ++stats.escapes;
      replan_reason = "escape from a stall";
    }
  }
  bool layer_now = false;
  double own_layer = std::numeric_limits<double>::quiet_NaN();  // this drone's layer, when it flies one
  if (cfg.additions.lost_link_layer && hears_nobody && !escaping &&
      (goal() - s.position).head<2>().norm() > cfg.policy.lost_link_descent_radius) {
    // The separation layer: the same way, at goal z +- the offset (above
    // when the altitude band leaves room, else below, else none).
    const double layer = layer_altitude(goal().z());
    if (std::isfinite(layer)) {
      layer_now = true;
      own_layer = layer;
      if (std::abs(s.position.z() - layer) > 0.1 * cfg.policy.lost_link_altitude_offset)
        detail::cut_way(s.position, cfg.policy.lost_link_climb_distance, req.via_points, req.local_goal,
                        req.goal_velocity, std::min(v_alloc, cfg.max_speed));
      req.local_goal.z() = layer;
      for (Vec3& v : req.via_points) v.z() = layer;
      req.goal_velocity.z() = 0.0;
    }
  }
  req.map = map;
  on_layer = layer_now && cfg.additions.quiet_paths;
  if (on_layer) {
    // What it last heard of the others, without the stale allowances
    // (growing to stale_margin_max, they froze silent drones in place)
    // and without their laid-out paths.
    layer_neighbours.clear();
    for (int j = 0; j < cfg.num_drones; ++j)
      if (j != id && others[j]) layer_neighbours.push_back(opt::Neighbour{j, *others[j], 0.0});
  }
  req.neighbours = on_layer ? &layer_neighbours : &neighbours;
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
    if (!cfg.additions.drop_core_term || (consecutive_failures < cfg.policy.core_term_drop_after && !escaping && !on_detour))
      req.extra_terms.push_back(opt::WeightedTerm{cfg.lambda_core, &core_penalty});
    else
      ++stats.core_term_dropped;
    if (cfg.additions.core_path_guides && !req.via_points.empty() && consecutive_failures >= cfg.policy.core_term_drop_after && !escaping &&
        !guide && !on_detour)
      ++stats.core_path_guides;
  }
  if (cfg.mode == FormationMode::kLaplacian && laplacian && cfg.lambda_core > 0 && !escaping)
    req.extra_terms.push_back(opt::WeightedTerm{cfg.lambda_core, &*laplacian});
  const bool formation_terms = !req.extra_terms.empty();
  // A neighbour gone quiet flies its separation layer (it hears nobody
  // either: the same rule, Additions::lost_link_layer). This drone keeps
  // short of the middle between its own goal's altitude and that layer, or
  // a conflict distance short of the layer where that is farther, a
  // soft ceiling (a floor for a layer below), so that no obstacle round
  // which it climbs takes it into the quiet drone's layer; never past
  // where it starts (a bound beyond the start pulls the plan faster than
  // a_max allows, and its plans fail on the limits). A drone already beyond
  // the layer (by as much again) stays beyond it until it is over its goal
  // (lost_link_descent_radius) rather than crossing it on the way. Taken
  // from the moment a neighbour is stale, or a keep-out band either side
  // of the layer that also holds drones from their goals, measured worse
  // (docs/experiments.md, "Links and faults").
  std::optional<opt::WeightedTerm> layer_term;
  if (on_layer) {
    // Held on its layer: the goal and the via points alone let the other
    // terms (the last-heard neighbours, the obstacles) take it back down
    // toward the others' altitude (e3-silent-3, seed 12: 1.8 -> 1.65 m
    // under a drone at 1.35 m, a collision).
    opt::AltitudeCost::Limits lim;
    lim.margin = 0.0;
    detail::hold_own_layer(lim, s.position.z(), goal().z(), own_layer, 0.1 * cfg.policy.lost_link_altitude_offset);
    layer_bound.set_limits(lim);
    layer_term = opt::WeightedTerm{planner.config().lambda_altitude, &layer_bound};
    req.extra_terms.push_back(*layer_term);
    ++stats.layer_holds;
  }
  if (cfg.additions.lost_link_layer && !on_layer && cfg.mode == FormationMode::kVirtualCore && core) {
    opt::AltitudeCost::Limits lim;
    lim.margin = 0.0;
    bool any = false;
    const double own_z = goal().z(), z = s.position.z();
    const bool far_from_goal = (goal() - s.position).head<2>().norm() > cfg.policy.lost_link_descent_radius;
    for (int j = 0; j < cfg.num_drones; ++j) {
      if (j == id || !(heard[j].quiet || heard[j].lost)) continue;
      const double layer = neighbour_layer(j);
      if (!std::isfinite(layer)) continue;
      detail::tighten_layer_bound(lim, z, own_z, layer, far_from_goal, planner.config().conflict_distance);
      any = true;
    }
    if (any && lim.z_max > lim.z_min) {
      layer_bound.set_limits(lim);
      layer_term = opt::WeightedTerm{planner.config().lambda_altitude, &layer_bound};
      req.extra_terms.push_back(*layer_term);
      ++stats.layer_ceilings;
    }
  }
  // A drone whose plans keep failing (braking or hovering) has time to
  // think: the budget doubles with every failure in a row, up to
  // plan_budget_growth_max times the nominal one.
  const double growth = cfg.additions.budget_growth
                            ? std::min(cfg.plan_budget_growth_max, std::pow(2.0, std::min(consecutive_failures, 10)))
                            : 1.0;
  if (growth > 1.0) ++stats.grown_budgets;
  const double budget = cfg.planner.time_budget_ms * growth;
  req.time_budget_ms = budget;
  const Stopwatch sw;
  opt::PlanResult pr = planner.plan(req);
  const double budget_left = budget - pr.cpu_ms;
  if (cfg.additions.drop_core_term_on_limits && pr.status == opt::PlanStatus::kFailed &&
      pr.reason == opt::PlanFailure::kLimitsExceeded && formation_terms && budget_left > 0.0) {
    // The formation term asks for more than this drone can fly (a slow
    // drone behind its slot): fly the feasible plan toward the slot and
    // let the speed allocation close the gap. One budget for both plans.
    req.extra_terms.clear();
    if (layer_term) req.extra_terms.push_back(*layer_term);
    ++stats.core_term_dropped_limits;
    req.time_budget_ms = budget_left;
    pr = planner.plan(req);
  }
  if (pr.budget_exhausted) ++stats.budget_cuts;
  if (pr.left_edge && !escaping && pr.status != opt::PlanStatus::kFailed) ++stats.edge_exits;
  r.timings.plan_ms += sw.cpu_ms();
  r.timings.plan_wall_ms += sw.wall_ms();
  if (r.timings.plan_ms > budget + 1.0 && log_enabled(LogLevel::kWarn)) {
    std::ostringstream os;
    os << "t=" << now << " drone " << id << ": replan took " << r.timings.plan_ms << " ms CPU (budget "
       << budget << "): planner cpu " << pr.cpu_ms << " guess " << pr.guess_ms << " solve "
       << pr.solve_ms << " check " << pr.check_ms << " (front end " << pr.front_end_ms << ") ms, " << pr.guesses << " guesses, " << pr.solves
       << " solves, " << pr.rebounds << " rebounds; v_max " << req.max_vel << " m/s (allocated " << v_alloc
       << "), knot span " << pr.knot_span << " s, "
       << (pr.trajectory.empty() ? 0 : pr.trajectory.control_points().cols()) << " control points, status "
       << opt::to_string(pr.status) << " (" << pr.detail << ")";
    log(LogLevel::kWarn, os.str());
  }
  r.replanned = true;
  ++stats.replans;
  last_replan = now;
  const bool braking = req.max_vel > v_alloc + 1e-9;
  replan_requested = false;
  if (braking) last_replan = now - cfg.replan_period + cfg.policy.braking_step;  // next step down
  if (pr.status != opt::PlanStatus::kFailed && !pr.trajectory.empty()) {
    consecutive_failures = 0;
    if (pr.guess != 0 && !pr.crept) ++stats.other_topologies;
    if (pr.crept) {
      ++stats.creeps;
      last_replan = now - cfg.replan_period + cfg.creep_replan_period;
    }
    traj = std::move(pr.trajectory);
    edge_leave_until = pr.left_edge ? opt::edge_exit_time(*traj, *map, opt::edge_leave_distance(*map))
                                    : -std::numeric_limits<double>::infinity();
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
  // Keep the old trajectory while it is safe for a while; otherwise stop.
  // Not into space the camera has not seen within the stopping distance
  // either: a plan refused for that ("unseen space within the stopping
  // distance") must not leave the drone flying its old trajectory there.
  const bool old_clear = traj && now < traj->end_time() && !traj_collides(now, std::min(traj->end_time(), now + 1.0));
  const bool old_free = old_clear && kept_stretch_seen(now);
  if (old_clear && !old_free) ++stats.unseen_stops;
  const bool old_ok = old_free && (!cfg.additions.conflict_stops || !drone_conflict(now));
  if (old_free && !old_ok) ++stats.conflict_stops;
  if (log_enabled(LogLevel::kDebug)) {
    std::ostringstream os;
    os << "t=" << now << " drone " << id << " at " << s.position.transpose() << " goal "
       << req.local_goal.transpose() << " (" << replan_reason << ", failure " << consecutive_failures << " in a row, "
       << (old_ok ? "keeps its trajectory" : "stops") << "): " << r.detail;
    log(LogLevel::kDebug, os.str());
  }
  if (old_ok) {
    r.status = AgentStatus::kPlanFailed;
    last_replan = now - cfg.replan_period + retry_delay();
    return;
  }
  if (auto stop = stop_trajectory(s, now)) {
    traj = std::move(*stop);
    edge_leave_until = -std::numeric_limits<double>::infinity();
    r.trajectory = *traj;
    r.outbox.emplace_back(comm::TrajectoryMsg{id, ++seq, to_data(*traj)});
  }
  ++stats.emergency_stops;
  r.status = AgentStatus::kEmergencyStop;
  last_replan = now - cfg.replan_period + retry_delay();
}

}  // namespace vcore::agent
