/// @file fallbacks.cpp
/// Agent::Impl, safety fallbacks (ours, agent::Additions): stop trajectories,
/// escape points, neighbour conflicts, progress tracking and coarse A* detours.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "impl.hpp"

namespace vcore::agent {

opt::AStarConfig Agent::Impl::detour_astar_config(double margin, double clearance) {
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
  // Beyond the inflation (AgentPolicy::detour_clearance): the optimizer
  // (soft clearance 0.5 m) cannot fly a smooth curve through gaps the
  // inflated map only just keeps open, and a detour through one leads the
  // drone to the same failure again and again (docs/experiments.md, E3 dense).
  a.clearance = clearance;
  return a;
}

opt::AStarConfig Agent::Impl::detour_astar_fine_config(double resolution) {
  opt::AStarConfig a = detour_astar_config(3.0, 0.0);
  a.resolution = resolution;
  a.max_expansions = 400000;
  return a;
}

std::optional<spline::UniformBSpline> Agent::Impl::stop_trajectory(const State& s, double now) const {
  return opt::choose_stop(s, traj ? &*traj : nullptr, *map, now, cfg.max_acc);
}

std::optional<Vec3> Agent::Impl::escape_point(const State& s, int attempt, double now) const {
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
  // Where the others are now (clamped to their trajectories: a finished or
  // hovering neighbour stays where it is). A way out through a neighbour is
  // none: two drones wedged in one shaft, one above the other, each had
  // the single escape of flying into the other and stayed wedged 90 s
  // (dense forest, 1.0 m/s, seed 48).
  struct Near {
    Vec3 p;
    double r;
  };
  std::vector<Near> near;
  near.reserve(neighbours.size());
  for (const opt::Neighbour& nb : neighbours) {
    if (nb.trajectory.empty()) continue;
    const double tn = std::clamp(now, nb.trajectory.start_time(), nb.trajectory.end_time());
    const Vec3 q = nb.trajectory.position(tn);
    if ((q - s.position).norm() < 3.0 + cfg.conflict_distance + nb.margin)
      near.push_back({q, cfg.conflict_distance + nb.margin});
  }
  auto clear_of_neighbours = [&](const Vec3& a, const Vec3& c) {
    const Vec3 ab = c - a;
    const double l2 = std::max(ab.squaredNorm(), 1e-12);
    for (const Near& n : near) {
      const double u = std::clamp((n.p - a).dot(ab) / l2, 0.0, 1.0);
      // Only where the way comes closer than the drone is already (a drone
      // too close to another may still move off).
      const double d = (a + u * ab - n.p).norm();
      if (d < n.r && d < (a - n.p).norm() - 1e-3) return false;
    }
    return true;
  };
  constexpr int kDirs = 16;
  // 0.5 m too: in a shaft a short step aside (up, for the upper of two
  // drones) can be the only one that frees the way.
  for (double r : {0.5, 1.0, 2.0, 3.0})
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
      if (!clear_of_neighbours(s.position, p)) continue;
      cands.push_back({(goal() - p).norm(), p});
    }
  if (cands.empty()) return std::nullopt;
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& c) { return a.score < c.score; });
  return cands[static_cast<std::size_t>(attempt) % cands.size()].p;
}

bool Agent::Impl::traj_collides(double t0, double t1) const {
  if (!traj) return false;
  // The edge exit's stretch: sensed cells only.
  for (double u = t0; u < std::min(edge_leave_until, t1); u += 0.05)
    if (map->raw_state(traj->position(u)) == map::CellState::kOccupied) return true;
  return opt::first_collision(*traj, *map, std::max(t0, std::min(edge_leave_until, t1)), t1, 0.05).has_value();
}

void Agent::Impl::safety_check(double now) {
  if (!traj || now - last_check < cfg.safety_check_period) return;
  last_check = now;
  const double t1 = std::min(traj->end_time(), now + 0.67 * traj->duration());
  if (traj_collides(now, t1)) {
    replan_requested = true;
    replan_reason = "collision ahead";
  } else if (drone_conflict(now)) {
    replan_requested = true;
    replan_reason = "drone conflict ahead";
  } else if (!kept_stretch_seen(now)) {
    // The stretch it could no longer stop short of reaches space the
    // camera has not seen (a shadow behind a trunk): plan now, not at
    // the next periodic replan; a failed plan then stops it short.
    ++stats.unseen_replans;
    replan_requested = true;
    replan_reason = "unseen space ahead";
  }
}

bool Agent::Impl::drone_conflict(double now) {
  if (!traj) return false;
  rebuild_neighbours();
  return opt::first_conflict(*traj, on_layer ? layer_neighbours : neighbours, now, now + cfg.conflict_horizon, 0.05,
                             cfg.conflict_distance, opt::ConflictRule::kNoCloserThanAtStart)
      .has_value();
}

bool Agent::Impl::kept_stretch_seen(double now) const {
  const opt::PlannerConfig& pc = planner.config();
  if (!pc.seen_stopping_prefix || !traj) return true;
  const double t1 =
      std::min(traj->end_time(), opt::seen_stretch_end(pc, now, traj->velocity(now).norm(), cfg.max_speed, cfg.max_acc));
  const Vec3 p0 = traj->position(now);
  const double near2 = map->inflation() * map->inflation();
  const double dt = std::min(0.05, 0.5 * map->resolution() / std::max(cfg.max_speed, 0.1));
  for (double t = now; t <= t1 + 1e-9; t += dt) {
    const Vec3 x = traj->position(std::min(t, t1));
    if ((x - p0).squaredNorm() > near2 && map->state(x) == map::CellState::kUnknown) return false;
  }
  return true;
}

void Agent::Impl::kept_band(double& z_lo, double& z_hi) const {
  opt::altitude_band(*map, planner.config(), z_lo, z_hi);
  z_lo += planner.config().altitude_margin;
  z_hi -= planner.config().altitude_margin;
}

double Agent::Impl::layer_altitude(double goal_z) const {
  double z_lo, z_hi;
  kept_band(z_lo, z_hi);
  const double off = cfg.policy.lost_link_altitude_offset;
  const double up = goal_z + off, down = goal_z - off;
  return up <= z_hi ? up : (down >= z_lo ? down : std::numeric_limits<double>::quiet_NaN());
}

double Agent::Impl::neighbour_layer(int j) const {
  if (!cfg.additions.lost_link_layer || cfg.mode != FormationMode::kVirtualCore || !core)
    return std::numeric_limits<double>::quiet_NaN();
  return layer_altitude(core->position(core->end_time()).z() + tmpl.offset(j).z());
}

bool Agent::Impl::chord_free(const Vec3& a, const Vec3& b) const {
  const double l = (b - a).norm();
  const double step = 0.5 * map->resolution();
  for (double u = 0.0; u <= l + 1e-9; u += step)
    if (map->is_occupied(a + (l > 1e-9 ? u / l : 0.0) * (b - a))) return false;
  return true;
}

double Agent::Impl::detour_remaining(const Vec3& p) const {
  const std::size_t k0 = nearest_detour_point(p);
  double len = (detour[k0] - p).norm();
  for (std::size_t k = k0; k + 1 < detour.size(); ++k) len += (detour[k + 1] - detour[k]).norm();
  return len;
}

std::size_t Agent::Impl::nearest_detour_point(const Vec3& p) const {
  std::size_t k0 = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < detour.size(); ++k)
    if ((detour[k] - p).squaredNorm() < best) {
      best = (detour[k] - p).squaredNorm();
      k0 = k;
    }
  return k0;
}

void Agent::Impl::track_progress(double now, const State& s, StepResult& r) {
  if (!cfg.additions.detours) return;
  const double d = (goal() - s.position).norm();
  bool progress = false;
  if (!std::isfinite(best_goal_dist) || d < best_goal_dist - cfg.policy.progress_distance) {
    best_goal_dist = d;
    progress = true;
  }
  // On a detour, progress is also the way left along it shrinking: a
  // detour may lead away from the goal first (out of a pocket, round a
  // thicket), and a drone flying it is not stuck.
  if (!detour.empty() && now < detour_until) {
    const double rem = detour_remaining(s.position);
    if (rem < best_detour_remaining - cfg.policy.progress_distance) {
      best_detour_remaining = rem;
      progress = true;
    }
  }
  if (progress) {
    best_goal_time = now;
    return;
  }
  // A detour laid through unknown space that the map now shows blocked
  // ahead (within a horizon) is searched again at once, not after the timeout.
  bool blocked_ahead = false;
  if (!detour.empty() && now < detour_until && now - last_detour_check >= cfg.policy.detour_check_period) {
    last_detour_check = now;
    const std::size_t k0 = nearest_detour_point(s.position);
    double acc = 0.0;
    for (std::size_t k = k0; k + 1 < detour.size() && acc < cfg.planner.planning_horizon && !blocked_ahead; ++k) {
      blocked_ahead = detour_chord_free[k] && !chord_free(detour[k], detour[k + 1]);
      acc += (detour[k + 1] - detour[k]).norm();
    }
  }
  // Plans failing in a row: the way the drone is led (its slot, the
  // straight line, an old detour) is blocked on its map; a detour to the
  // goal now, not only after progress_timeout (at most once per
  // detour_search_period while they keep failing).
  if (consecutive_failures >= cfg.policy.detour_after_failures && !guide &&
      now - last_failure_detour >= cfg.policy.detour_search_period) {
    last_failure_detour = now;
    if (search_detour(now, s, r)) {
      ++stats.detours;
      ++stats.failure_detours;
    }
    return;
  }
  if (!blocked_ahead && (now - best_goal_time < cfg.progress_timeout || guide)) return;
  best_goal_time = now;  // at most one search per timeout
  best_goal_dist = d;
  if (!blocked_ahead && !detour.empty() && now < detour_until) avoid_stuck_passage(now, s.position);
  if (search_detour(now, s, r)) ++stats.detours;
}

void Agent::Impl::record_trails(double now) {
  if (!cfg.additions.trails || !cfg.additions.detours || now - last_trail_sample < cfg.policy.trail_period) return;
  last_trail_sample = now;
  const double cell = trails.cell();
  for (std::size_t j = 0; j < others.size(); ++j) {
    // Only a fresh neighbour on its trajectory: a stale or lost one may
    // not be where its last trajectory says.
    std::optional<Vec3>& last = trail_last[j];
    if (static_cast<DroneId>(j) == id || !others[j] || heard[j].stale || heard[j].lost) {
      last.reset();
      continue;
    }
    const spline::UniformBSpline& t = *others[j];
    if (now < t.start_time() || now > t.end_time()) {
      last.reset();
      continue;
    }
    const Vec3 q = t.position(now);
    if (last && (q - *last).norm() < cell) continue;
    // The stretch since the last point (added before), at half a cell (a
    // short one: a jump means the neighbour was not followed in between).
    const Vec3 from = last ? *last : q;
    const double len = (q - from).norm();
    const int n = len <= 4.0 * cell ? static_cast<int>(std::ceil(len / (0.5 * cell))) : 0;
    for (int k = 1; k < n; ++k) trails.add(from + (q - from) * (static_cast<double>(k) / n), static_cast<int>(j));
    trails.add(q, static_cast<int>(j));
    last = q;
  }
}

bool Agent::Impl::search_detour(double now, const State& s, StepResult& r) {
  for (std::size_t k = detour_avoid.size(); k-- > 0;)
    if (detour_avoid_until[k] <= now) {
      detour_avoid.erase(detour_avoid.begin() + static_cast<std::ptrdiff_t>(k));
      detour_avoid_until.erase(detour_avoid_until.begin() + static_cast<std::ptrdiff_t>(k));
    }
  const double t0 = now_ms();
  WorkMeter meter;
  const CpuBudget budget(cfg.detour_budget_ms, &meter, cfg.planner.budget_clock == opt::BudgetClock::kWork);
  Vec3List path;
  // Inside the altitude band the plans keep, and its soft margin: a
  // detour along the floor or the ceiling leads where the camera has not
  // looked (a trunk's foot) and where no plan may go.
  double z_lo, z_hi;
  kept_band(z_lo, z_hi);
  if (z_lo > z_hi) z_lo = z_hi = 0.5 * (z_lo + z_hi);
  const double cell = detour_astar.config().resolution;  // start and goal inside
  z_lo = std::min({z_lo, s.position.z() - cell, goal().z() - cell});
  z_hi = std::max({z_hi, s.position.z() + cell, goal().z() + cell});
  // Only the trails of neighbours still heard: the way a drone that has
  // gone quiet flew leads to where it may now be (the quiet paths keep
  // the others off it).
  if (cfg.additions.trails) {
    std::uint64_t active = ~std::uint64_t{0};
    for (std::size_t j = 0; j < heard.size(); ++j)
      if (static_cast<DroneId>(j) != id && (heard[j].stale || heard[j].lost))
        active &= ~opt::FreeHints::bit(static_cast<int>(j));
    trails.set_active(active);
  }
  static const char* const kTiers[] = {"near the drone", "whole map", "whole map, no clearance",
                                       "map resolution, near the drone"};
  const char* tier = "";
  auto search = [&] {
    opt::AStarStatus st = opt::AStarStatus::kNoPath;
    int k = 0;
    for (opt::AStar* a : {&detour_astar, &detour_astar_wide, &detour_astar_narrow, &detour_astar_fine}) {
      tier = kTiers[k++];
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
  if (tier == kTiers[3]) ++stats.fine_detours;
  if (cfg.additions.trails && trails.size() > 0)
    for (const Vec3& p : path)
      if (trails.contains(p)) {
        ++stats.trail_detours;
        break;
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
  best_detour_remaining = detour_remaining(s.position);
  replan_requested = true;
  replan_reason = "detour to the goal";
  if (log_enabled(LogLevel::kInfo)) {
    double len = 0.0;
    for (std::size_t k = 1; k < detour.size(); ++k) len += (detour[k] - detour[k - 1]).norm();
    log_event(now, "detour of " + std::to_string(detour.size()) + " points, " + std::to_string(len) + " m to the goal (" +
                       tier + (trails.size() > 0 ? ", " + std::to_string(trails.size()) + " trail cells" : std::string()) +
                       ")");
  }
  if (log_enabled(LogLevel::kDebug)) {
    std::ostringstream os;
    os << "t=" << now << " drone " << id << ": detour points:";
    for (const Vec3& p : detour) os << ' ' << fmt(p);
    log(LogLevel::kDebug, os.str());
  }
  return true;
}

void Agent::Impl::avoid_stuck_passage(double now, const Vec3& p) {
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

}  // namespace vcore::agent
