#include "vcore/sim/simulation.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "vcore/core/cpu_budget.hpp"
#include "vcore/core/error.hpp"
#include "vcore/sim/bus.hpp"
#include "vcore/sim/runner.hpp"
#include "vcore/sim/search_events.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/solution.hpp"
#include "vcore/sim/truth.hpp"
#include "worker_pool.hpp"

namespace vcore::sim {

namespace {

/// Seed of a sub-stream of a trial (world, bus, ...): splitmix64 of the pair.
std::uint64_t substream(std::uint64_t trial_seed, std::uint64_t salt) {
  std::uint64_t z = trial_seed + 0x9E3779B97F4A7C15ull * (salt + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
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
  const auto& fields = agent::reported_agent_counters();
  std::vector<std::uint64_t> sum(fields.size(), 0);
  for (const agent::Agent& a : agents) {
    ms.merge(a.message_stats());
    for (std::size_t k = 0; k < fields.size(); ++k) sum[k] += a.stats().*fields[k].field;
  }
  c.emplace_back("accepted", ms.total_accepted());
  c.emplace_back("refused", ms.total_refused());
  for (std::size_t r = 1; r < comm::kNumRejections; ++r) {
    const auto why = static_cast<comm::Rejection>(r);
    if (ms.refused(why) > 0) c.emplace_back(std::string("refused.") + comm::to_string(why), ms.refused(why));
  }
  // Delivery, then our additions to the paper's method: how often each fired.
  for (std::size_t k = 0; k < fields.size(); ++k) c.emplace_back(fields[k].name, sum[k]);
  return c;
}


}  // namespace

struct Simulation::Impl {
  Scenario sc;  // a copy: the caller's may go away
  int n;
  World world;
  TruthChecker truth;
  TrialRecord rec;
  std::vector<std::unique_ptr<map::VoxelGrid>> maps;
  std::vector<DepthCamera> cams;
  std::vector<agent::Agent> agents;
  Bus bus;
  std::vector<double> clock;  // each drone's offset from the shared clock [s]
  std::vector<double> fault_at;
  std::vector<FaultSpec::Kind> fault_kind;
  std::vector<bool> gone;  // down: removed from the world
  std::vector<State> state;
  std::vector<std::optional<spline::UniformBSpline>> exec;
  std::vector<double> yaw, next_sense;
  std::vector<std::optional<Vec3>> last_guide;  // the ALAS guide point last recorded per drone
  double dt;
  double lag;
  double min_clear = std::numeric_limits<double>::infinity();
  double min_pair = std::numeric_limits<double>::infinity();
  std::vector<std::vector<comm::Message>> inbox;  // per drone, this step's deliveries
  std::vector<std::vector<agent::Sighting>> sightings;  // per drone, this step's camera detections
  std::vector<agent::StepResult> result;          // per drone, this step's plan
  std::vector<std::string> error;                 // per drone: what its agent threw this step
  detail::WorkerPool pool;
  bool profile;  // SimulationOptions::profile_phases
  PhaseTimes times;
  SolutionTracker solutions;  // solution_ms (docs/scenarios.md): see vcore/sim/solution.hpp
  long steps;
  long k = 0;
  bool over = false;
  bool finished = false;

  static BusConfig bus_config(const Scenario& sc, std::uint64_t seed) {
    BusConfig bc;
    bc.latency_s = sc.comms.latency_ms * 1e-3;
    bc.drop_rate = sc.comms.drop_rate;
    bc.range_m = sc.comms.range_m.value_or(0.0);
    bc.seed = substream(seed, 1);
    return bc;
  }

  Impl(const Scenario& s, int trial, const SimulationOptions& so, std::uint64_t seed)
      : sc(s),
        n(s.swarm.size()),
        world(build_world(s, seed)),
        truth(world, s.swarm.body_radius),
        rec(new_trial_record(s, trial, world)),
        bus(n, bus_config(s, seed)),
        clock(n, 0.0),
        fault_at(n, std::numeric_limits<double>::infinity()),
        fault_kind(n, FaultSpec::Kind::kSilent),
        gone(n, false),
        state(n),
        exec(n),
        yaw(n),
        next_sense(n, 0.0),
        last_guide(n),
        dt(s.sim.dt),
        lag(s.sim.tracking_lag),
        inbox(n),
        sightings(n),
        result(n),
        error(n),
        pool(so.threads),
        profile(so.profile_phases),
        solutions(n),
        steps(static_cast<long>(std::ceil(s.time_limit / s.sim.dt))) {
    // Per-drone maps, cameras, agents.
    const map::VoxelGridConfig gc = drone_map_config(sc, so.map);
    const DepthCameraConfig cam_cfg = DepthCameraConfig::from(sc.sensor, so.map.resolution);
    maps.reserve(n);
    cams.reserve(n);
    agents.reserve(n);  // no agent is moved while the others are built
    for (int i = 0; i < n; ++i) {
      maps.push_back(std::make_unique<map::VoxelGrid>(gc));
      cams.emplace_back(cam_cfg);
      agents.emplace_back(agent_config(sc, i), i, *maps.back());
    }
    // Each drone's clock: shared time + its offset (comms.clock_skew_ms). The
    // agent lives on its own clock; the trajectories it hands over are
    // executed on that clock too.
    if (sc.comms.clock_skew_ms > 0) {
      std::mt19937_64 rng(substream(seed, 2));
      std::uniform_real_distribution<double> u(-sc.comms.clock_skew_ms * 1e-3, sc.comms.clock_skew_ms * 1e-3);
      for (double& c : clock) c = u(rng);
    }
    rec.clock_offsets = clock;
    // Faults: a silent drone is muted on the bus; a down drone leaves the world.
    for (const FaultSpec& f : sc.faults) {
      fault_at[f.drone] = f.at;
      fault_kind[f.drone] = f.kind;
      rec.faults.push_back(TrialFault{f.drone, f.at, to_string(f.kind)});
    }
    for (int i = 0; i < n; ++i) {
      state[i].position = sc.swarm.start[i];
      const Vec3 d = sc.swarm.goals[i] - sc.swarm.start[i];
      yaw[i] = std::atan2(d.y(), d.x());
    }
  }

  void fail(Failure f, double t, int drone, int other, const Vec3& where, std::string detail) {
    rec.failure = f;
    rec.failure_time = t;
    rec.failure_detail = std::move(detail);
    rec.events.push_back(TrialEvent{t, drone, other, where, to_string(f)});
  }

  // ---- the phases of one step at shared time t ----

  void record_states(double t) {
    // The executed motion (a removed drone's series ends where it left).
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      rec.drones[i].t.push_back(t);
      rec.drones[i].position.push_back(state[i].position);
      rec.drones[i].velocity.push_back(state[i].velocity);
    }
  }

  void apply_faults(double t) {
    // A down drone's series ends with this step's sample.
    for (int i = 0; i < n; ++i) {
      if (gone[i] || !(t + 1e-9 >= fault_at[i]) || bus.muted(i)) continue;
      bus.set_muted(i, true);
      if (fault_kind[i] == FaultSpec::Kind::kDown) gone[i] = true;
      rec.events.push_back(TrialEvent{t, i, -1, state[i].position, std::string("fault_") + to_string(fault_kind[i])});
    }
  }

  void record_core(double t) {
    if (k % 10 != 0) return;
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

  /// The trial goes on while any drone still in the world is on its way,
  /// a silent one too: its outcome then says whether its own plan brought
  /// it home, and it must not hit anything until it is there. Success is
  /// judged on the drones without a fault (metrics).
  bool all_home() const {
    for (int i = 0; i < n; ++i)
      if (!gone[i] && (state[i].position - sc.swarm.goals[i]).norm() > rec.goal_tolerance) return false;
    return true;
  }

  /// Where drone i's camera points: toward its position yaw_look_ahead_s
  /// ahead on the trajectory it flies (as a velocity, so that camera_yaw
  /// keeps the last yaw when that point is where it is), else its velocity.
  Vec3 look_direction(int i, double t) const {
    const double ahead = sc.sensor.yaw_look_ahead_s;
    if (ahead <= 0.0 || !exec[i]) return state[i].velocity;
    return (state_on(*exec[i], t + clock[i] + ahead).position - state[i].position) / ahead;
  }

  /// The drones camera i sees this frame (sensor.detect_drones): inside
  /// its field of view and range, the line of sight to the body's centre
  /// not blocked by an obstacle. Writes only sightings[i].
  void detect_drones(int i, double t) {
    const Vec3& p = state[i].position;
    const double half_h = 0.5 * sc.sensor.fov_h_deg * M_PI / 180.0, half_v = 0.5 * sc.sensor.fov_v_deg * M_PI / 180.0;
    for (int j = 0; j < n; ++j) {
      if (j == i || gone[j]) continue;
      const Vec3 d = state[j].position - p;
      const double dist = d.norm();
      if (dist < 1e-6 || dist > sc.sensor.range) continue;
      const double bearing = std::remainder(std::atan2(d.y(), d.x()) - yaw[i], 2.0 * M_PI);
      const double elevation = std::atan2(d.z(), d.head<2>().norm());
      if (std::abs(bearing) > half_h || std::abs(elevation) > half_v) continue;
      if (world.ray_cast(p, d / dist, dist) < dist) continue;
      sightings[i].push_back(agent::Sighting{j, state[j].position, state[j].velocity, t + clock[i]});
    }
  }

  void sense(double t) {
    // Each drone's own camera into its own map, at the camera rate (drone i
    // touches only its camera, map, yaw and schedule: any thread may run it).
    pool.for_each(n, [&](int i) {
      if (gone[i]) return;
      if (t + 1e-9 >= next_sense[i]) {
        yaw[i] = camera_yaw(look_direction(i, t), yaw[i]);
        cams[i].sense(world, state[i].position, yaw[i], *maps[i]);
        next_sense[i] += cams[i].period();
        if (sc.sensor.detect_drones) detect_drones(i, t);
      }
    });
  }

  void communicate(double t) {
    bus.set_time(t);
    for (int i = 0; i < n; ++i) bus.set_position(i, state[i].position);
    // The deliveries are taken off the bus here, in drone order; each agent
    // reads its own at the start of the plan phase.
    for (int i = 0; i < n; ++i) {
      inbox[i].clear();
      if (!gone[i]) bus.endpoint(i).receive(inbox[i]);
    }
  }

  /// Drone i's part of the plan phase: its messages, odometry and step. It
  /// reads and writes only drone i's agent (which reads only its own map)
  /// and slot i of the outputs, so any thread may run it.
  void plan_drone(int i, double t) {
    error[i].clear();
    result[i] = agent::StepResult{};
    if (gone[i]) return;
    try {
      for (const auto& m : inbox[i]) agents[i].on_message(m, t + clock[i]);
      for (const agent::Sighting& si : sightings[i]) agents[i].on_sighting(si, t + clock[i]);
      sightings[i].clear();
      agents[i].on_odometry(state[i], t + clock[i]);
      result[i] = agents[i].step(t + clock[i]);
    } catch (const std::exception& e) {  // the agent promises not to throw: record, stop
      error[i] = std::string("agent threw: ") + e.what();
    }
  }

  void plan(double t) {
    pool.for_each(n, [&](int i) { plan_drone(i, t); });
    lap(times.plan);
    // Applied in drone order: the bus sees the same publications in the same
    // order for any thread count.
    for (int i = 0; i < n; ++i) {
      if (gone[i]) continue;
      if (!error[i].empty()) {
        fail(Failure::kPlannerError, t, i, -1, state[i].position, error[i]);
        return;
      }
      agent::StepResult& r = result[i];
      // The large-obstacle steps and each new ALAS guide point, for the
      // series' events (the replay page's timeline).
      append_search_events(t, t + clock[i], i, state[i].position, r, rec.events);
      const std::optional<Vec3>& g = agents[i].guide_point();
      if (g && !(last_guide[i] && *last_guide[i] == *g))
        rec.events.push_back(TrialEvent{t, i, -1, *g, "guide_point"});
      last_guide[i] = g;
      if (r.replanned) rec.replan_ms.push_back(r.timings.plan_ms);
      if (r.core_replanned) ++rec.core_replans;
      solutions.add(SolutionStep::of(t, agents[i], r));
      if (r.trajectory) exec[i] = std::move(r.trajectory);
      for (const auto& m : r.outbox) bus.endpoint(i).publish(m);
    }
  }

  std::vector<State> move(double t) const {
    // Motion over [t, t + dt] along the trajectory, on the drone's clock.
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
    return next;
  }

  void check(double t, const std::vector<State>& next) {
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
  }

  double mark = 0.0;  // thread CPU time at the end of the last timed phase [ms]
  /// Charge the CPU time since the last mark to `phase` (with profile).
  void lap(double& phase) {
    if (!profile) return;
    const double c = thread_cpu_ms();
    phase += c - mark;
    mark = c;
  }

  bool step() {
    if (over) return false;
    if (profile) mark = thread_cpu_ms();
    const double t = k * dt;
    record_states(t);
    apply_faults(t);
    record_core(t);
    if (all_home() || k == steps) {  // k == steps: time limit, metrics derive the timeout
      over = true;
      lap(times.record);
      return false;
    }
    lap(times.record);
    sense(t);
    lap(times.sense);
    communicate(t);
    lap(times.communicate);
    plan(t);  // charges times.plan itself, the rest to apply
    lap(times.apply);
    if (rec.failure != Failure::kNone) {
      over = true;
      return false;
    }
    std::vector<State> next = move(t);
    lap(times.move);
    check(t, next);
    lap(times.check);
    state = std::move(next);
    ++k;
    if (rec.failure != Failure::kNone) over = true;
    return !over;
  }

  TrialRecord finish() {
    over = true;
    if (finished) throw Error("Simulation::finish: called twice");
    finished = true;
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
    rec.solution_wall_ms = solutions.solution_wall_ms();
    rec.solution_latency_s = solutions.latency_s();
    return std::move(rec);
  }

  void require_drone(int i, const char* what) const {
    if (i < 0 || i >= n)
      throw Error(std::string("Simulation::") + what + ": drone " + std::to_string(i) + " outside [0, " +
                  std::to_string(n) + ")");
  }
};

namespace {
const Scenario& checked(const Scenario& sc, const SimulationOptions& o) {
  if (o.threads < 1) throw Error("SimulationOptions.threads: " + std::to_string(o.threads) + " must be >= 1");
  if (!is_method(sc.method)) sc.fail("method", "unknown method '" + sc.method + "' (see vcore-sim list-methods)");
  return sc;
}
}  // namespace

Simulation::Simulation(const Scenario& sc, int trial, const SimMapConfig& map)
    : Simulation(sc, trial, SimulationOptions{map, 1}) {}
Simulation::Simulation(const Scenario& sc, int trial, const SimulationOptions& options)
    : impl_(std::make_unique<Impl>(checked(sc, options), trial, options,
                                   sc.seed + static_cast<std::uint64_t>(trial))) {}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

bool Simulation::step() { return impl_->step(); }
bool Simulation::done() const noexcept { return impl_->over; }
double Simulation::time() const noexcept { return impl_->k * impl_->dt; }
int Simulation::size() const noexcept { return impl_->n; }
const State& Simulation::state(int i) const {
  impl_->require_drone(i, "state");
  return impl_->state[i];
}
bool Simulation::in_world(int i) const {
  impl_->require_drone(i, "in_world");
  return !impl_->gone[i];
}
double Simulation::clock_offset(int i) const {
  impl_->require_drone(i, "clock_offset");
  return impl_->clock[i];
}
const agent::Agent& Simulation::agent(int i) const {
  impl_->require_drone(i, "agent");
  return impl_->agents[i];
}
const map::VoxelGrid& Simulation::map(int i) const {
  impl_->require_drone(i, "map");
  return *impl_->maps[i];
}
const World& Simulation::world() const noexcept { return impl_->world; }
const TrialRecord& Simulation::record() const noexcept { return impl_->rec; }
const PhaseTimes& Simulation::phase_times() const noexcept { return impl_->times; }
TrialRecord Simulation::finish() { return impl_->finish(); }

}  // namespace vcore::sim
