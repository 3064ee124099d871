/// @file delivery.cpp
/// Agent::Impl, delivery (docs/integration.md, "Delivery"): messages in
/// (validated, versioned), neighbours and their age, our re-sends and relays.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "impl.hpp"

namespace vcore::agent {

spline::UniformBSpline Agent::Impl::sighting_line(const Sighting& si) const {
  constexpr double dt = 0.25;
  const int k = std::max(1, static_cast<int>(std::ceil(cfg.sighting_horizon / dt)));
  ControlPoints q(3, k + 3);
  for (int i = 0; i < k + 3; ++i) q.col(i) = si.position + si.velocity * ((i - 1) * dt);
  return spline::UniformBSpline(q, 3, dt, si.stamp);
}

void Agent::Impl::on_sighting(const Sighting& si, double now) {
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

void Agent::Impl::rebuild_neighbours() {
  if (!neighbours_dirty) {
    if (!any_trajectory_changed) return;
    // Only trajectories replaced: the same list with those entries updated.
    for (std::size_t j = 0; j < trajectory_changed.size(); ++j) {
      if (!trajectory_changed[j]) continue;
      trajectory_changed[j] = 0;
      if (neighbour_slot[j] >= 0) neighbours[static_cast<std::size_t>(neighbour_slot[j])].trajectory = *others[j];
    }
    any_trajectory_changed = false;
    return;
  }
  neighbours.clear();
  std::fill(neighbour_slot.begin(), neighbour_slot.end(), -1);
  std::fill(trajectory_changed.begin(), trajectory_changed.end(), 0);
  any_trajectory_changed = false;
  for (int j = 0; j < cfg.num_drones; ++j) {
    if (j == id) continue;
    if (heard[j].on_sighting) {
      neighbours.push_back(opt::Neighbour{j, sighting_line(*heard[j].seen), cfg.sighting_margin});
      continue;
    }
    if (!others[j]) continue;
    if (!heard[j].lost) {
      neighbour_slot[static_cast<std::size_t>(j)] = static_cast<int>(neighbours.size());
      neighbours.push_back(opt::Neighbour{j, *others[j], heard[j].margin});
      if (heard[j].quiet) add_quiet_path(j);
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
      // A silent drone hears nobody either and flies its separation layer
      // (Additions::lost_link_layer, the same rule here as there): it is
      // avoided at its slot on the layer too, so that no drone climbs into
      // it round an obstacle (docs/experiments.md, "Links and faults").
      if (cfg.additions.lost_link_layer) {
        const double layer = layer_altitude(q.col(q.cols() - 1).z());
        if (std::isfinite(layer)) {
          q.row(2).setConstant(layer);
          neighbours.push_back(opt::Neighbour{
              j, spline::UniformBSpline(q, its->degree(), its->knot_span(), its->start_time()), cfg.lost_margin});
        }
      }
    }
  }
  neighbours_dirty = false;
}

void Agent::Impl::add_quiet_path(int j) {
  // Static points along its trajectory from when it was last heard until
  // it counts as lost: wherever on it the quiet drone may have stopped.
  const spline::UniformBSpline& tr = *others[j];
  const double t0 = std::max(tr.start_time(), heard[j].stamp);
  const double t1 = std::min(tr.end_time(), heard[j].stamp + cfg.neighbour_lost_age);
  const double spacing = cfg.policy.quiet_path_spacing;
  const double layer = neighbour_layer(j);
  constexpr int kMaxPoints = 32;
  int added = 0;
  Vec3 last = Vec3::Constant(std::numeric_limits<double>::infinity());
  for (double t = t0; t <= t1 + 1e-9 && added < kMaxPoints; t += 0.02) {
    const Vec3 x = tr.position(std::min(t, t1));
    if ((x - last).norm() < spacing && t + 0.02 <= t1) continue;
    ControlPoints q(3, 4);
    q.colwise() = x;
    neighbours.push_back(opt::Neighbour{j, spline::UniformBSpline(q, 3, 1.0, t0), 0.0});
    // It climbs (or sinks) to its separation layer from where it stopped
    // hearing us (Additions::lost_link_layer): avoided above it there too.
    if (std::isfinite(layer) && std::abs(layer - x.z()) > 0.5 * cfg.policy.lost_link_altitude_offset) {
      q.row(2).setConstant(layer);
      neighbours.push_back(opt::Neighbour{j, spline::UniformBSpline(q, 3, 1.0, t0), 0.0});
    }
    last = x;
    ++added;
  }
}

void Agent::Impl::update_peers(double now) {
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
    const bool quiet = cfg.additions.quiet_paths && age > cfg.policy.lost_link_age && !lost;
    if (quiet && !p.quiet) ++stats.quiet_paths;
    if (lost != p.lost || margin != p.margin || quiet != p.quiet) neighbours_dirty = true;
    p.quiet = quiet;
    p.stale = stale;
    p.lost = lost;
    p.margin = margin;
  }
  // Nobody heard for lost_link_age: this drone's own radio is the likely
  // fault (Additions::lost_link_layer).
  bool nobody = cfg.num_drones > 1;
  const double quiet_age = cfg.policy.lost_link_age;
  for (int j = 0; j < cfg.num_drones && nobody; ++j) {
    if (j == id) continue;
    nobody = others[j] ? now - heard[j].stamp > quiet_age : (!std::isnan(first_step) && now - first_step > quiet_age);
  }
  if (nobody != hears_nobody) {
    hears_nobody = nobody;
    if (cfg.additions.lost_link_layer) {
      replan_requested = true;
      replan_reason = nobody ? "hears nobody: separation layer" : "heard again: back to the formation's altitude";
      if (nobody) ++stats.lost_link_layers;
      if (log_enabled(LogLevel::kWarn)) {
        std::ostringstream os;
        os << "t=" << now << " drone " << id << ": " << replan_reason;
        log(LogLevel::kWarn, os.str());
      }
    }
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

void Agent::Impl::maybe_relay(DroneId j, double now) {
  if (cfg.mode != FormationMode::kVirtualCore || !core) return;
  Peer& p = heard[j];
  if (!core_key_less(p.core_version, p.core_issuer, core_track.version(), core_track.issuer())) return;
  if (now - core_since < cfg.core_relay_period || now - p.last_relay < cfg.core_relay_period) return;
  p.last_relay = now;
  relay_to.push_back(j);
}

formation::CoreUpdateStatus Agent::Impl::apply_core(const spline::UniformBSpline& s, std::uint32_t version,
                                                    DroneId issuer, double now) {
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

void Agent::Impl::refuse(const comm::Message& msg, comm::Rejection r) {
  msg_stats.record(msg, r);
  ++stats.messages_refused;
  if (r == comm::Rejection::kStale) ++stats.messages_stale;
}

void Agent::Impl::on_message(const comm::Message& msg, double now) {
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
        // The first trajectory of a drone adds it to the neighbours; a
        // later one replaces its entry only.
        if (!others[t->sender]) neighbours_dirty = true;
        others[t->sender] = from_data(t->spline);
        if (laplacian) laplacian->set_trajectory(t->sender, &*others[t->sender]);
        trajectory_changed[static_cast<std::size_t>(t->sender)] = 1;
        any_trajectory_changed = true;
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

void Agent::Impl::announce(double now, StepResult& r) {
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

}  // namespace vcore::agent
