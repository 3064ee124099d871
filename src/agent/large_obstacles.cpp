/// @file large_obstacles.cpp
/// Agent::Impl, large obstacles (section III): detection along the core
/// (Alg. 1), the collaborative boundary search driven by one loop (action,
/// execute, result), core re-plans through g_c and ALAS guide points
/// (eq. 11-14).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "impl.hpp"

namespace vcore::agent {

search::PeerPositions Agent::Impl::peer_positions(double now) const {
  search::PeerPositions peers;
  for (int j = 0; j < cfg.num_drones; ++j)
    if (j != id && others[j] && !heard[j].lost) peers.emplace_back(j, others[j]->position(now));
  return peers;
}

double Agent::Impl::nearest_core_time(const Vec3& p, double t_hi, double step) const {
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

double Agent::Impl::swarm_core_time(double now) const {
  Vec3 c = odom.position - tmpl.offset(id);
  int k = 1;
  for (int j = 0; j < cfg.num_drones; ++j)
    if (j != id && others[j] && !heard[j].lost) {
      c += others[j]->position(now) - tmpl.offset(j);
      ++k;
    }
  return nearest_core_time(c / k, now, 0.1);
}

Vec3 Agent::Impl::travel_past(const Vec3& g_c, const Vec3& collision_point) const {
  Vec3 v_d = g_c - collision_point;
  v_d.z() = 0.0;
  Vec3 n = tmpl.core_goal() - collision_point;
  n.z() = 0.0;
  if (v_d.norm() > 1e-6) n -= n.dot(v_d.normalized()) * v_d.normalized();
  return n.norm() > 1e-6 ? Vec3(n.normalized()) : Vec3::Zero();
}

bool Agent::Impl::replan_core_through(const Vec3& g_c, const Vec3& collision_point, double now,
                                      double speed_factor, StepResult& r) {
  const Stopwatch sw;
  formation::CoreRequest req;
  const double t = swarm_core_time(now);
  req.start = core->position(t);
  // Round the obstacle's end instead of cutting its corner: besides g_c
  // (section III-C) the core passes a point level with g_c on the
  // approach side and one on the far side, up to R away along the
  // direction of travel n (perpendicular to v_d). Our addition to the
  // paper (Additions::round_obstacle_ends), which gives g_c alone: a
  // straight run from the core to g_c passes the end of the obstacle
  // within a body length.
  const Vec3 n = travel_past(g_c, collision_point);
  Vec3List via;
  const bool rounding = cfg.additions.round_obstacle_ends && n.norm() > 0.5;
  if (rounding) {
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
  if (rounding) ++stats.core_roundings;
  return true;
}

bool Agent::Impl::detour_free(const Vec3& collision_point, const Vec3& p_b) const {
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

void Agent::Impl::set_guide(const Vec3& g_c, double now, StepResult& r) {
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
  if (ours) ac.s_max = cfg.policy.alas_scale_max;  // never spread wider than the formation
  ac.min_separation = cfg.policy.alas_min_separation;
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
  guide_until = t_c + cfg.policy.guide_lifetime;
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

void Agent::Impl::process(search::SearchOutput out, double now, const State& s, StepResult& r) {
  // A chain is at most kMaxChain outputs long; the last one's action runs,
  // its result is not fed back (a local search that resolves, its core
  // re-plan and the resolution broadcast take three).
  constexpr int kMaxChain = 5;
  for (int k = 0; k < kMaxChain; ++k) {
    std::optional<search::SearchOutput> next = execute(out, now, s, r, k + 1 < kMaxChain);
    if (!next) return;
    out = std::move(*next);
  }
}

std::optional<search::SearchOutput> Agent::Impl::execute(const search::SearchOutput& out, double now, const State& s,
                                                         StepResult& r, bool feed) {
  std::optional<search::SearchOutput> next;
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
      search::LocalSearchResult lr = to_local_result(bp);
      lr.found = lr.found && detour_free(a.collision_point, bp.boundary_point);
      r.timings.search_ms += sw.cpu_ms();
      r.timings.search_wall_ms += sw.wall_ms();
      if (log_enabled(LogLevel::kInfo))
        log_event(now, std::string("local boundary search: ") +
                           (lr.found ? "gap at " + fmt(lr.boundary_point) : std::string("no gap")) + " (" +
                           std::to_string(sw.cpu_ms()) + " ms)");
      if (feed) next = fsm.on_local_result(now, lr, s.position, peer_positions(now));
      break;
    }
    case search::ActionKind::kReplanCore: {
      if (replan_core_through(a.core_guide_point, a.collision_point, now, 1.0, r)) {
        if (feed) next = fsm.on_core_replanned(now, core_track.version());
        set_guide(a.core_guide_point, now, r);
      }
      search_cooldown_until = now + cfg.policy.search_cooldown;
      break;
    }
    case search::ActionKind::kApplyResolution:
      pending_resolution = a;
      search_cooldown_until = now + cfg.policy.search_cooldown;
      break;
    case search::ActionKind::kUseFarthestEndpoint: {
      // Nobody found the end: aim past the farthest endpoint, and slow the
      // swarm down by slowing its core (speed allocation follows).
      const Vec3 away = a.endpoint - a.collision_point;
      const Vec3 g_c = a.endpoint + tmpl.radius() * (away.norm() > 1e-9 ? Vec3(away.normalized()) : Vec3::Zero());
      ++stats.unresolved_searches;
      const double slow = cfg.additions.slow_core_after_unresolved ? cfg.policy.unresolved_speed_factor : 1.0;
      if (replan_core_through(g_c, a.collision_point, now, slow, r)) {
        set_guide(g_c, now, r);
        const Vec3 along(away.x(), away.y(), 0.0);
        if (slow < 1.0 && along.norm() > 1e-9)
          slowed = SlowedCore{core_track.version(), a.collision_point, a.endpoint, along.normalized(),
                              now + cfg.policy.detection_period};
      }
      search_cooldown_until = now + cfg.policy.search_cooldown;
      break;
    }
  }
  return next;
}

void Agent::Impl::restore_core_speed(double now, StepResult& r) {
  if (!slowed || now < slowed->next_check) return;
  if (!cfg.additions.restore_core_speed || core_track.version() != slowed->version || core_track.issuer() != id) {
    slowed.reset();  // re-planned since (by anyone): nothing of ours to restore
    return;
  }
  slowed->next_check = now + cfg.policy.detection_period;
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

void Agent::Impl::handle_large_obstacles(double now, const State& s, StepResult& r) {
  // The peers' positions now, evaluated once and only when a search needs
  // them (a waiting search does not: N - 1 evaluations every step).
  std::optional<search::PeerPositions> peers_now;
  auto peers = [&]() -> const search::PeerPositions& {
    if (!peers_now) peers_now = peer_positions(now);
    return *peers_now;
  };
  for (const auto& m : inbox_search) {
    if (const auto* a = std::get_if<comm::ActivationMsg>(&m)) process(fsm.on_activation(*a, now), now, s, r);
    else if (const auto* b = std::get_if<comm::BoundaryResolvedMsg>(&m)) process(fsm.on_resolved(*b, now), now, s, r);
  }
  inbox_search.clear();
  static const search::PeerPositions kNone;
  process(fsm.tick(now, s.position, fsm.state() == search::SearchState::kWaiting ? kNone : peers()), now, s, r);
  if (pending_resolution && core_track.version() >= pending_resolution->core_version) {
    set_guide(pending_resolution->core_guide_point, now, r);
    pending_resolution.reset();
  }
  if (fsm.state() != search::SearchState::kWaiting || now < search_cooldown_until) return;
  restore_core_speed(now, r);
  if (now - last_detect < cfg.policy.detection_period) return;
  last_detect = now;
  const Stopwatch sw;
  const obstacle::DetectionResult det = detector.detect(*map, *core, swarm_core_time(now));
  const double det_ms = sw.cpu_ms(), det_wall_ms = sw.wall_ms();
  r.timings.detection_ms += det_ms;
  if (det.status != obstacle::DetectionStatus::kLargeObstacle) return;
  if (log_enabled(LogLevel::kInfo))
    log_event(now, "large obstacle at " + fmt(det.collision_point) + ", endpoints " + fmt(det.obstacle.endpoint1) +
                     " " + fmt(det.obstacle.endpoint2) + " (" + std::to_string(det_ms) + " ms)");
  search::SearchOutput out = fsm.initiate(now, to_report(det), s.position, peers());
  if (out.event == search::SearchEvent::kInitiated) {
    r.large_obstacle_declared = true;
    r.timings.search_ms += det_ms;
    r.timings.search_wall_ms += det_wall_ms;
    ++stats.large_obstacles;
  }
  process(std::move(out), now, s, r);
}

}  // namespace vcore::agent
