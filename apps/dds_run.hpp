#pragma once
// `vcore-sim run --transport dds`: every trial flown by N vcore-node
// processes over Cyclone DDS, watched by a monitor in this process.
#include <string>
#include <utility>
#include <vector>

#include "vcore/sim/metrics.hpp"
#include "vcore/sim/scenario.hpp"

namespace vcore_app {

struct DdsRunOptions {
  std::string scenario_path;  ///< handed to every node
  std::string node_binary;    ///< path of vcore-node
  std::string work_dir;       ///< node logs and reports go here (created)
  int domain = 0;             ///< DDS domain of the run (0..230)
  double time_scale = 1.0;    ///< simulated seconds per wall second
  double startup_s = 2.0;     ///< wall seconds between spawning and the shared t = 0
  double lost_after_s = 5.0;  ///< wall seconds without a state: the drone is lost
  double state_rate = 20.0;   ///< nodes' StateMsg rate [Hz of the shared clock]
  bool loopback = true;       ///< nodes and monitor pinned to loopback (kLoopbackConfig)
  std::string log_level = "off";
  /// Flags forwarded to every node (--seed, --method, --speed as given).
  std::vector<std::string> forward;
  /// Fault injection: SIGKILL drone `first` at shared time `second` [s].
  std::vector<std::pair<int, double>> kills;
  /// Late join: drone `first` joins at shared time `second` [s].
  std::vector<std::pair<int, double>> late;
  bool quiet = false;
};

/// Outcome of one node process of one trial (also written to nodes.json).
struct NodeOutcome {
  int trial = 0;
  int drone = 0;
  std::string outcome;       ///< node report: arrived, time_limit, signal, error; "killed"/"crashed" without report
  int exit_code = -1;        ///< exit status, or -signal when killed by a signal
  bool lost = false;         ///< the monitor reported the drone lost
  bool killed_by_us = false; ///< fault injection (--kill)
  std::vector<unsigned long long> trajectories_from;  ///< trajectories received per sender (node report)
  unsigned long long states_received = 0;             ///< by the monitor
  double max_step_latency_s = 0.0;  ///< node report: slowest step (sense, receive, plan), shared s
  unsigned long long late_steps = 0;  ///< node report: steps later than its --max-lead
  std::string messages_json = "{}";  ///< node report: messages accepted / refused by reason (JSON)
};

/// Runs every trial of the scenario; fills `nodes`. Throws vcore::Error when
/// a node cannot be started or DDS fails.
std::vector<vcore::sim::TrialMetrics> run_trials_dds(const vcore::sim::Scenario& scenario, const DdsRunOptions& options,
                                                     std::vector<NodeOutcome>& nodes);

/// nodes.json text.
std::string nodes_json(const std::vector<NodeOutcome>& nodes);

/// Stop request from a signal handler of the program (ends the current trial).
void request_stop() noexcept;

}  // namespace vcore_app
