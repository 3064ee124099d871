#pragma once
/// @file solution.hpp
/// solution_ms bookkeeping (docs/scenarios.md, "What a trial measures"): compute time
/// from the step a drone declares a large obstacle to the step at which
/// every drone holds a trajectory planned on the re-planned core, summed
/// over the compute on the critical path:
///   the chain that produced the winning core: the declaring detection, the
///   local boundary searches along the activation path that led to the
///   resolver (each drone's chain work starts after that of the drone that
///   activated it; searches on the other side run in parallel and do not
///   count), the resolver's core re-plan;
///   + the slowest drone's (ALAS guide point + replan on the new core),
///   since those run in parallel, one per drone.
/// A later core re-plan inside an open solution (e.g. the 17 m wall's
/// second re-plan) restarts the "every drone holds it" condition; its chain
/// is the re-planning drone's path total (which includes the earlier work
/// it waited for).
///
/// Used by the in-process runner step by step and by the DDS launcher on
/// the merged, time-ordered step logs of the vcore-node processes.
#include <cstdint>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/core/types.hpp"

namespace vcore::sim {

/// What one drone's agent step reported (agent::StepResult, flattened).
struct SolutionStep {
  double time = 0.0;  ///< shared clock [s]
  DroneId drone = 0;
  bool large_obstacle_declared = false;
  bool core_replanned = false;
  bool replanned_on_new_core = false;
  std::uint32_t core_version = 0;  ///< the drone's core key after the step: version ...
  DroneId core_issuer = -1;        ///< ... and issuer (formation::CoreTrack order)
  double search_ms = 0.0;          ///< CPU, includes alas_ms
  double alas_ms = 0.0;
  double plan_ms = 0.0;
  double search_wall_ms = 0.0;     ///< the same three on the wall clock
  double alas_wall_ms = 0.0;
  double plan_wall_ms = 0.0;
  std::vector<DroneId> activations_to;  ///< receivers of the ActivationMsgs sent in the step
  /// The fields of one agent step (`r` returned by `agent.step(time)`).
  static SolutionStep of(double time, const agent::Agent& agent, const agent::StepResult& r);
  /// Is the step worth logging at all (any field the tracker reads)?
  bool relevant() const noexcept {
    return large_obstacle_declared || core_replanned || replanned_on_new_core || search_ms > 0.0 ||
           !activations_to.empty();
  }
};

class SolutionTracker {
 public:
  /// @throws ConfigError for num_drones < 1.
  explicit SolutionTracker(int num_drones);
  /// Steps in time order (ties in any order). Steps of unknown drones are ignored.
  void add(const SolutionStep& s);
  /// One per completed solution [ms of CPU time].
  const std::vector<double>& solution_ms() const noexcept { return cpu_.solutions; }
  /// The chain part of each (before the drones' own ALAS + replan) [ms CPU].
  const std::vector<double>& chain_ms() const noexcept { return cpu_.chains; }
  /// The same critical path summed over wall-clock times [ms] (a loaded
  /// computer inflates these, not solution_ms()).
  const std::vector<double>& solution_wall_ms() const noexcept { return wall_.solutions; }
  /// Simulated seconds from declaration to completion, summed over the solutions.
  double latency_s() const noexcept { return latency_s_; }
  bool open() const noexcept { return open_; }

 private:
  int n_;
  bool open_ = false, have_version_ = false;
  double declared_at_ = 0.0;
  std::uint32_t version_ = 0;
  DroneId issuer_ = -1;
  /// The critical-path sums of one clock (CPU or wall).
  struct Channel {
    double chain = 0.0;
    std::vector<double> acc, pending;  // critical-path chain work by drone
    std::vector<double> alas, final;
    std::vector<double> solutions, chains;
    void reset(int n);
    void work(std::size_t i, double search_ms, double alas_ms, const std::vector<DroneId>& to, int n);
  };
  Channel cpu_, wall_;
  std::vector<char> done_;
  double latency_s_ = 0.0;
};

}  // namespace vcore::sim
