#include "vcore/sim/runner.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include "vcore/agent/agent.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/bus.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/solution.hpp"
#include "vcore/sim/truth.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

const std::vector<MethodInfo>& methods() {
  static const std::vector<MethodInfo> m = {
      {"vcore", "the paper: virtual core penalty, dynamic speed allocation, large-obstacle search"},
      {"ego_swarm", "EGO-Swarm-style baseline: every drone to its own goal, reciprocal avoidance"},
      {"ego_formation", "EGO-formation-style baseline: normalized-Laplacian formation cost"},
  };
  return m;
}

bool is_method(const std::string& name) {
  for (const auto& m : methods())
    if (m.name == name) return true;
  return false;
}

namespace {

agent::FormationMode mode_of(const std::string& method) {
  if (method == "vcore") return agent::FormationMode::kVirtualCore;
  if (method == "ego_formation") return agent::FormationMode::kLaplacian;
  return agent::FormationMode::kNone;
}

/// Seed of a sub-stream of a trial (world, bus, ...): splitmix64 of the pair.
std::uint64_t substream(std::uint64_t trial_seed, std::uint64_t salt) {
  std::uint64_t z = trial_seed + 0x9E3779B97F4A7C15ull * (salt + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

PlotWorld plot_world(const World& w) {
  PlotWorld p;
  p.bounds_min = w.bounds().min();
  p.bounds_max = w.bounds().max();
  for (const auto& c : w.cylinders()) p.cylinders.push_back(PlotCylinder{c.center, c.radius, c.height});
  for (const auto& b : w.boxes()) p.boxes.push_back(PlotBox{b.center, b.size, b.yaw * 180.0 / M_PI});
  return p;
}

/// The drone's executed state at time t on its trajectory (rest at the end).
State state_on(const spline::UniformBSpline& s, double t) {
  if (t >= s.end_time()) return State{s.position(s.end_time()), Vec3::Zero(), Vec3::Zero()};
  return State{s.position(t), s.velocity(t), s.acceleration(t)};
}

/// The trial's link and message counters (results.json "counters").
Counters link_counters(const Bus& bus, const std::vector<agent::Agent>& agents) {
  Counters c{{"sent", bus.sent()}, {"delivered", bus.delivered()}, {"dropped", bus.dropped()},
             {"muted", bus.muted_messages()}};
  comm::MessageStats ms;
  agent::AgentStats sum;
  for (const agent::Agent& a : agents) {
    ms.merge(a.message_stats());
    const agent::AgentStats& s = a.stats();
    sum.trajectory_resends += s.trajectory_resends;
    sum.core_resends += s.core_resends;
    sum.core_relays += s.core_relays;
    sum.core_timeouts += s.core_timeouts;
    sum.neighbours_stale += s.neighbours_stale;
    sum.neighbours_lost += s.neighbours_lost;
    sum.stamps_ahead += s.stamps_ahead;
  }
  c.emplace_back("accepted", ms.total_accepted());
  c.emplace_back("refused", ms.total_refused());
  for (std::size_t r = 1; r < comm::kNumRejections; ++r) {
    const auto why = static_cast<comm::Rejection>(r);
    if (ms.refused(why) > 0) c.emplace_back(std::string("refused.") + comm::to_string(why), ms.refused(why));
  }
  c.emplace_back("trajectory_resends", sum.trajectory_resends);
  c.emplace_back("core_resends", sum.core_resends);
  c.emplace_back("core_relays", sum.core_relays);
  c.emplace_back("core_timeouts", sum.core_timeouts);
  c.emplace_back("neighbours_stale", sum.neighbours_stale);
  c.emplace_back("neighbours_lost", sum.neighbours_lost);
  c.emplace_back("stamps_ahead", sum.stamps_ahead);
  return c;
}

}  // namespace

agent::AgentConfig agent_config(const Scenario& sc, int i) {
  agent::AgentConfig ac;
  ac.mode = mode_of(sc.method);
  ac.num_drones = sc.swarm.size();
  ac.starts = sc.swarm.start;
  ac.goals = sc.swarm.goals;
  ac.max_speed = sc.swarm.max_speed.at(i);
  ac.max_acc = sc.swarm.max_acc;
  ac.core_speed = sc.core.speed;
  ac.radius_margin = sc.core.radius_margin;
  ac.lambda_smooth = sc.planner.lambda.smooth;
  ac.lambda_feasibility = sc.planner.lambda.feasibility;
  ac.lambda_collision = sc.planner.lambda.collision;
  ac.lambda_swarm = sc.planner.lambda.swarm;
  ac.lambda_core = sc.planner.lambda.core;
  ac.speed_allocation = sc.planner.speed_allocation;
  ac.speed_allocation_start = sc.planner.speed_allocation_start;
  ac.deviation_tau = sc.planner.deviation_tau;
  ac.check_horizon = sc.planner.check_horizon;
  ac.plan_time_budget_ms = sc.planner.time_budget_ms;
  ac.large_obstacle_handling = sc.planner.large_obstacle_handling;
  ac.large_obstacle_delta = sc.planner.large_obstacle_delta;
  return ac;
}

map::VoxelGridConfig drone_map_config(const Scenario& sc, const SimMapConfig& mc) {
  map::VoxelGridConfig gc;
  gc.bounds = sc.world.bounds;
  gc.resolution = mc.resolution;
  gc.inflation = sc.swarm.body_radius + mc.extra_inflation;
  return gc;
}

spline::UniformBSpline reference_core(const Scenario& sc) {
  const formation::FormationTemplate tmpl(sc.swarm.start, sc.swarm.goals,
                                          formation::FormationConfig{sc.core.radius_margin, std::nullopt});
  formation::CoreRequest req;
  req.start = tmpl.core_start();
  req.goal = tmpl.core_goal();
  req.start_time = 0.0;
  formation::CoreConfig cc;
  cc.speed = sc.core.speed;
  cc.max_acc = sc.swarm.max_acc;
  return formation::plan_core(req, cc).trajectory;
}

TrialRecord new_trial_record(const Scenario& sc, int trial, const World& world) {
  TrialRecord rec;
  rec.trial = trial;
  rec.seed = sc.seed + static_cast<std::uint64_t>(trial);
  rec.method = sc.method;
  rec.speed = sc.core.speed;
  rec.goals = sc.swarm.goals;
  rec.time_limit = sc.time_limit;
  rec.world = plot_world(world);
  rec.drones.resize(sc.swarm.size());
  const formation::FormationTemplate tmpl(sc.swarm.start, sc.swarm.goals,
                                          formation::FormationConfig{sc.core.radius_margin, std::nullopt});
  rec.reference_core = reference_core(sc);
  rec.formation_offsets = tmpl.offsets();
  return rec;
}

TrialRecord run_trial(const Scenario& sc, int trial, const SimMapConfig& mc) {
  if (!is_method(sc.method)) sc.fail("method", "unknown method '" + sc.method + "' (see vcore-sim list-methods)");
  const std::uint64_t seed = sc.seed + static_cast<std::uint64_t>(trial);
  const int n = sc.swarm.size();
  const World world = build_world(sc, seed);
  const TruthChecker truth(world, sc.swarm.body_radius);

  TrialRecord rec = new_trial_record(sc, trial, world);

  // Per-drone maps, cameras, agents.
  const map::VoxelGridConfig gc = drone_map_config(sc, mc);
  std::vector<std::unique_ptr<map::VoxelGrid>> maps;
  std::vector<DepthCamera> cams;
  std::vector<agent::Agent> agents;
  const DepthCameraConfig cam_cfg = DepthCameraConfig::from(sc.sensor, mc.resolution);
  for (int i = 0; i < n; ++i) {
    maps.push_back(std::make_unique<map::VoxelGrid>(gc));
    cams.emplace_back(cam_cfg);
    agents.emplace_back(agent_config(sc, i), i, *maps.back());
  }

  BusConfig bc;
  bc.latency_s = sc.comms.latency_ms * 1e-3;
  bc.drop_rate = sc.comms.drop_rate;
  bc.range_m = sc.comms.range_m.value_or(0.0);
  bc.seed = substream(seed, 1);
  Bus bus(n, bc);

  // Each drone's clock: shared time + its offset (comms.clock_skew_ms). The
  // agent lives on its own clock; the trajectories it hands over are
  // executed on that clock too.
  std::vector<double> clock(n, 0.0);
  if (sc.comms.clock_skew_ms > 0) {
    std::mt19937_64 rng(substream(seed, 2));
    std::uniform_real_distribution<double> u(-sc.comms.clock_skew_ms * 1e-3, sc.comms.clock_skew_ms * 1e-3);
    for (double& c : clock) c = u(rng);
  }
  rec.clock_offsets = clock;
  // Faults: a silent drone is muted on the bus; a down drone leaves the world.
  std::vector<double> fault_at(n, std::numeric_limits<double>::infinity());
  std::vector<FaultSpec::Kind> fault_kind(n, FaultSpec::Kind::kSilent);
  for (const FaultSpec& f : sc.faults) {
    fault_at[f.drone] = f.at;
    fault_kind[f.drone] = f.kind;
    rec.faults.push_back(TrialFault{f.drone, f.at, to_string(f.kind)});
  }
  std::vector<bool> gone(n, false);  // down: removed from the world

  std::vector<State> state(n);
  std::vector<std::optional<spline::UniformBSpline>> exec(n);
  std::vector<double> yaw(n), next_sense(n, 0.0);
  std::vector<bool> at_goal(n, false);
  for (int i = 0; i < n; ++i) {
    state[i].position = sc.swarm.start[i];
    const Vec3 d = sc.swarm.goals[i] - sc.swarm.start[i];
    yaw[i] = std::atan2(d.y(), d.x());
  }

  const double dt = sc.sim.dt;
  const double lag = sc.sim.tracking_lag;
  double min_clear = std::numeric_limits<double>::infinity();
  double min_pair = std::numeric_limits<double>::infinity();
  std::vector<comm::Message> inbox;
  // solution_ms (docs/scenarios.md): see vcore/sim/solution.hpp.
  SolutionTracker solutions(n);
  const long steps = static_cast<long>(std::ceil(sc.time_limit / dt));
  auto fail = [&](Failure f, double t, int drone, int other, const Vec3& where, std::string detail) {
    rec.failure = f;
    rec.failure_time = t;
    rec.failure_detail = std::move(detail);
    rec.events.push_back(TrialEvent{t, drone, other, where, to_string(f)});
  };

  for (long k = 0; k <= steps && rec.failure == Failure::kNone; ++k) {
    const double t = k * dt;
    // Record the executed motion (a removed drone's series ends where it left).
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      rec.drones[i].t.push_back(t);
      rec.drones[i].position.push_back(state[i].position);
      rec.drones[i].velocity.push_back(state[i].velocity);
    }
    // Faults due by now (a down drone's series ends with this sample).
    for (int i = 0; i < n; ++i) {
      if (gone[i] || !(t + 1e-9 >= fault_at[i]) || bus.muted(i)) continue;
      bus.set_muted(i, true);
      if (fault_kind[i] == FaultSpec::Kind::kDown) gone[i] = true;
      rec.events.push_back(TrialEvent{t, i, -1, state[i].position, std::string("fault_") + to_string(fault_kind[i])});
    }
    if (k % 10 == 0) {
      // The core as the first drone still in the world holds it.
      for (int i = 0; i < n; ++i) {
        if (gone[i]) continue;
        if (agents[i].core()) {
          rec.actual_core.t.push_back(t);
          rec.actual_core.position.push_back(agents[i].core()->position(t + clock[i]));
        }
        break;
      }
    }
    // The trial goes on while any drone still in the world is on its way,
    // a silent one too: its outcome then says whether its own plan brought
    // it home, and it must not hit anything until it is there. Success is
    // judged on the drones without a fault (metrics).
    bool all_home = true;
    for (int i = 0; i < n; ++i) {
      at_goal[i] = (state[i].position - sc.swarm.goals[i]).norm() <= rec.goal_tolerance;
      all_home = all_home && (at_goal[i] || gone[i]);
    }
    if (all_home) break;
    if (k == steps) break;  // time limit: metrics derive the timeout

    // Sensing: each drone's own camera into its own map.
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      if (t + 1e-9 >= next_sense[i]) {
        yaw[i] = camera_yaw(state[i].velocity, yaw[i]);
        cams[i].sense(world, state[i].position, yaw[i], *maps[i]);
        next_sense[i] += cams[i].period();
      }
    }
    // Messages, odometry, planning.
    bus.set_time(t);
    for (int i = 0; i < n; ++i) bus.set_position(i, state[i].position);
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      inbox.clear();
      bus.endpoint(i).receive(inbox);
      for (const auto& m : inbox) agents[i].on_message(m, t + clock[i]);
    }
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      agents[i].on_odometry(state[i], t + clock[i]);
      agent::StepResult r;
      try {
        r = agents[i].step(t + clock[i]);
      } catch (const std::exception& e) {  // the agent promises not to throw: record, stop
        fail(Failure::kPlannerError, t, i, -1, state[i].position, std::string("agent threw: ") + e.what());
        break;
      }
      if (r.replanned) rec.replan_ms.push_back(r.timings.plan_ms);
      if (r.core_replanned) ++rec.core_replans;
      solutions.add(SolutionStep::of(t, agents[i], r));
      if (r.trajectory) exec[i] = std::move(r.trajectory);
      for (const auto& m : r.outbox) bus.endpoint(i).publish(m);
    }
    // Motion over [t, t + dt].
    std::vector<State> next = state;
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      if (!exec[i]) {
        next[i].velocity.setZero();
        next[i].acceleration.setZero();
        continue;
      }
      const State ref = state_on(*exec[i], t + dt + clock[i]);
      if (lag > 0.0) {
        const double a = 1.0 - std::exp(-dt / lag);
        next[i].position = state[i].position + a * (ref.position - state[i].position);
        next[i].velocity = (next[i].position - state[i].position) / dt;
        next[i].acceleration = (next[i].velocity - state[i].velocity) / dt;
      } else {
        next[i] = ref;
      }
    }
    // Truth on the executed step: obstacles, bounds, other bodies.
    for (int i = 0; i < n && rec.failure == Failure::kNone; ++i) {
      if (gone[i]) continue;
      const SegmentCheck c = truth.check_segment(state[i].position, next[i].position);
      min_clear = std::min(min_clear, c.min_clearance);
      if (c.collides) {
        fail(Failure::kObstacleCollision, t + dt, i, -1, c.contact_point,
             "drone " + std::to_string(i) + " hit obstacle " + std::to_string(c.obstacle));
      } else if (!truth.segment_in_bounds(state[i].position, next[i].position)) {
        fail(Failure::kOutOfBounds, t + dt, i, -1, next[i].position, "drone " + std::to_string(i) + " left the bounds");
      }
    }
    for (int i = 0; i < n && rec.failure == Failure::kNone; ++i)
      for (int j = i + 1; j < n && rec.failure == Failure::kNone; ++j) {
        if (gone[i] || gone[j]) continue;
        const double d = synchronous_distance(state[i].position, next[i].position, state[j].position, next[j].position);
        min_pair = std::min(min_pair, d);
        if (d < 2.0 * sc.swarm.body_radius)
          fail(Failure::kDroneCollision, t + dt, i, j, next[i].position,
               "drones " + std::to_string(i) + " and " + std::to_string(j));
      }
    state = std::move(next);
  }
  if (rec.failure != Failure::kNone) {
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      rec.drones[i].t.push_back(rec.failure_time);
      rec.drones[i].position.push_back(state[i].position);
      rec.drones[i].velocity.push_back(state[i].velocity);
    }
  }
  for (const agent::Agent& a : agents) rec.failed_replans += static_cast<int>(a.stats().plan_failures);
  rec.counters = link_counters(bus, agents);
  rec.min_obstacle_clearance = min_clear;
  rec.min_inter_drone_distance = min_pair;
  rec.solution_ms = solutions.solution_ms();
  rec.solution_chain_ms = solutions.chain_ms();
  rec.solution_latency_s = solutions.latency_s();
  return rec;
}

std::vector<TrialMetrics> run_trials(const Scenario& sc, const RunOptions& opt) {
  if (!is_method(sc.method)) sc.fail("method", "unknown method '" + sc.method + "' (see vcore-sim list-methods)");
  const int total = sc.trials;
  std::vector<TrialMetrics> out(total);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const int k = next.fetch_add(1);
      if (k >= total) return;
      try {
        out[k] = compute_metrics(run_trial(sc, k, opt.map));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = total;
        return;
      }
      const int d = ++done;
      if (opt.on_progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        opt.on_progress(d, total);
      }
    }
  };
  const int jobs = std::max(1, std::min(opt.jobs, total));
  std::vector<std::thread> pool;
  for (int j = 1; j < jobs; ++j) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace vcore::sim
