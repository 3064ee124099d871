#pragma once
/// @file runner.hpp
/// The Monte-Carlo trial runner: one trial = one world drawn from the
/// trial's seed, N agents each with its own map filled only by its own depth
/// camera, every message through the bus, motion along the trajectories the
/// planners hand over, collision truth on the executed path (FCL), metrics.
#include <functional>
#include <string>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/metrics.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/simulation.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

struct MethodInfo {
  std::string name;
  std::string description;
};
/// Every method `--method` accepts (vcore-sim list-methods).
const std::vector<MethodInfo>& methods();
bool is_method(const std::string& name);

/// The agent configuration of drone i in a scenario (method, speeds,
/// weights, allocation, large-obstacle settings). Shared by the in-process
/// runner and the one-process-per-drone node.
agent::AgentConfig agent_config(const Scenario& scenario, int drone);
/// The voxel-grid configuration of every drone's own map.
map::VoxelGridConfig drone_map_config(const Scenario& scenario, const SimMapConfig& map = {});
/// The reference core of a scenario (eq. 1-2 at core.speed, from t = 0),
/// used to measure every method alike.
spline::UniformBSpline reference_core(const Scenario& scenario);

/// A TrialRecord with everything known before trial k flies: trial, seed,
/// method, speed, goals, time limit, the plot world, the reference core and
/// the formation offsets; one empty series per drone.
TrialRecord new_trial_record(const Scenario& scenario, int trial, const World& world);

/// Run trial k of the scenario (seed = scenario.seed + k): a Simulation
/// (vcore/sim/simulation.hpp) stepped to its end. Never throws for planner
/// failures (they become the trial's failure); throws vcore::Error for an
/// invalid scenario (unknown method, ...).
TrialRecord run_trial(const Scenario& scenario, int trial, const SimMapConfig& map = {});
/// Same, with simulation options (threads within the trial).
TrialRecord run_trial(const Scenario& scenario, int trial, const SimulationOptions& options);

struct RunOptions {
  int jobs = 1;  ///< trials run in parallel (results do not depend on it)
  /// Threads within each trial (SimulationOptions::threads; results do not
  /// depend on it), >= 1. A run uses up to jobs x threads threads.
  int threads = 1;
  SimMapConfig map;
  /// Called after each finished trial with (done, total); may be empty.
  std::function<void(int, int)> on_progress;
};

/// Run every trial of the scenario and compute its metrics, in trial order.
std::vector<TrialMetrics> run_trials(const Scenario& scenario, const RunOptions& options);

}  // namespace vcore::sim
