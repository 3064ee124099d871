#pragma once
/// @file simulation.hpp
/// One trial of the simulator as an object an integrator can drive step by
/// step (software in the loop): the world drawn from the trial's seed, N
/// agents each with its own map filled only by its own depth camera, every
/// message through the bus, motion along the trajectories the planners hand
/// over, collision truth on the executed path (FCL).
///
/// Each step() advances the shared clock by the scenario's sim.dt in fixed
/// phases, in this order:
///
///   1. record   the executed states at t (the trial's series)
///   2. faults   faults due by t take effect (silent: muted; down: removed)
///   3. arrival  the trial ends when every drone still in the world is home
///               (or at the time limit)
///   4. sense    each drone's camera into its own map, at the camera rate
///   5. communicate  bus deliveries due by t to each agent
///   6. plan     odometry and Agent::step(t) for every drone (its outbox
///               goes onto the bus, its trajectory is executed from now on)
///
/// With SimulationOptions::threads > 1 the drones of phases 4 and 6 are
/// handled by that many threads: each drone's camera writes only its own
/// map, and each agent reads only its own map and the messages delivered to
/// it in phase 5; the results of phase 6 (outboxes onto the bus, events,
/// trajectories) are then applied in drone order, exactly as with one
/// thread. A trial's record is therefore the same for any thread count
/// (with the scenario's default `planner.budget_clock: work`; with `cpu`
/// a budget-limited plan depends on the machine's timing, with any number
/// of threads).
///   7. move     every drone along its trajectory over [t, t + dt]
///   8. check    truth on the executed segment: obstacles, bounds, bodies
///
/// run_trial() is `Simulation s(...); while (s.step()) {} return s.finish();`.
/// Between steps the caller may read every agent, map and state (and, for
/// its own experiments, inject messages through the bus it does not see:
/// the class is the harness, the agents are the library).
#include <memory>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/core/types.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/metrics.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

/// Map settings of every simulated drone.
struct SimMapConfig {
  double resolution = 0.1;        ///< voxel edge [m] (EGO-Swarm: 0.1)
  double extra_inflation = 0.1;   ///< inflation = body_radius + this [m]
};

/// How a Simulation runs (none of it changes the results).
struct SimulationOptions {
  SimMapConfig map;
  /// Threads that sense and plan the drones within a step, >= 1 (1: all on
  /// the caller's thread). Started by the Simulation, joined by its destructor.
  int threads = 1;
  /// Time the phases (phase_times()): two reads of the thread's CPU clock
  /// per phase and step, each a system call of about 1 us on a virtual
  /// machine (about 4 % of an E3 trial's CPU). Off: phase_times() stays 0.
  bool profile_phases = false;
};

/// Where a Simulation's time went: CPU time of the thread calling step(),
/// per phase, summed over the steps so far [ms], with
/// SimulationOptions::profile_phases (all 0 without). With threads > 1 the
/// workers' share of sense and plan is not in it (profile with one thread).
struct PhaseTimes {
  double record = 0.0;       ///< record, faults, arrival
  double sense = 0.0;        ///< depth cameras into the maps
  double communicate = 0.0;  ///< bus deliveries
  double plan = 0.0;         ///< the agents' on_message / on_odometry / step
  double apply = 0.0;        ///< outboxes onto the bus, events, solution tracking
  double move = 0.0;         ///< motion along the trajectories
  double check = 0.0;        ///< truth: obstacles, bounds, drone pairs
  double total() const noexcept { return record + sense + communicate + plan + apply + move + check; }
};

class Simulation {
 public:
  /// Trial k of the scenario (seed = scenario.seed + k): builds the world,
  /// the maps, cameras, agents and the bus; time 0, nothing sensed yet.
  /// @throws vcore::Error for an invalid scenario (unknown method, ...).
  Simulation(const Scenario& scenario, int trial, const SimMapConfig& map = {});
  /// Same, with options (threads); throws vcore::Error for threads < 1.
  Simulation(const Scenario& scenario, int trial, const SimulationOptions& options);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  /// One step of the phases above. Returns false (and does nothing more)
  /// once the trial is over: every drone still in the world home, the time
  /// limit reached, or a failure (collision, bounds, an agent that threw).
  bool step();
  /// The trial is over (step() would return false).
  bool done() const noexcept;

  /// Shared time of the next step [s] (k * dt).
  double time() const noexcept;
  int size() const noexcept;
  /// Drone i's executed state now (its last state when it left the world).
  const State& state(int i) const;
  /// Drone i is still simulated (not removed by a `down` fault).
  bool in_world(int i) const;
  /// Drone i's clock offset from the shared clock [s] (comms.clock_skew_ms).
  double clock_offset(int i) const;
  const agent::Agent& agent(int i) const;
  /// Drone i's own map (what its camera has seen).
  const map::VoxelGrid& map(int i) const;
  const World& world() const noexcept;
  /// The record so far (series, events, failure).
  const TrialRecord& record() const noexcept;
  /// CPU time per phase so far (see PhaseTimes; 0 unless profile_phases).
  const PhaseTimes& phase_times() const noexcept;

  /// Close the trial (final samples, counters, clearances, solution times)
  /// and hand over its record. Callable at any time; the object is spent
  /// afterwards (step() returns false).
  TrialRecord finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vcore::sim
