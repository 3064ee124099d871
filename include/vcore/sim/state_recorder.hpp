#pragma once
/// @file state_recorder.hpp
/// Builds the TrialRecord of a trial flown by separate processes (one
/// vcore-node per drone over DDS, `vcore-sim run --transport dds`) from the
/// StateMsgs a monitor receives:
/// the executed series from the states, collision truth on consecutive
/// states (TruthChecker: body capsule of each drone between two of its
/// states; drone pairs on a common grid, positions linear between states),
/// and failures (physical ones found by the truth, lost drones reported by
/// the caller). Needs no middleware: the caller hands over the states.
///
/// Differences to the in-process runner (sim::run_trial): samples are the
/// node's state rate (e.g. 20 Hz) rather than every sim step, and a lost
/// drone does not end the record (the others fly on); a physical failure is
/// kept at its time and the record is cut there by finish().
#include <optional>
#include <string>
#include <vector>

#include "vcore/comm/messages.hpp"
#include "vcore/sim/metrics.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/truth.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

struct StateRecorderConfig {
  /// Grid step of the drone-to-drone check [s] (positions linear between states), > 0.
  double pair_check_step = 0.02;
};

class StateRecorder {
 public:
  /// Sets up the record as the runner does for trial k (seed = scenario.seed + k):
  /// goals, reference core, formation offsets, time limit, the true world.
  StateRecorder(const Scenario& scenario, int trial, const StateRecorderConfig& config = {});

  /// One state of drone msg.sender (ignored: unknown sender, non-finite
  /// values, a time not after the drone's previous state). Runs the obstacle
  /// and bounds truth on the step from the previous state. Returns whether
  /// it was recorded.
  bool add(const comm::StateMsg& msg);
  /// A core trajectory seen on the wire: the newest version is kept and
  /// sampled (10 Hz, at the times of drone 0's states) into the record's
  /// actual_core for the plots. Invalid splines are ignored.
  void add_core(const comm::CoreTrajectoryMsg& msg);
  /// Drone `drone` is lost at simulated time t: a planner_error failure
  /// "drone i lost" (or `detail`), unless an earlier failure exists.
  void mark_lost(int drone, double t, const std::string& detail = {});
  /// A physical failure (collision, out of bounds) has been found so far.
  bool physical_failure() const noexcept { return physical_.has_value(); }
  /// Time of the drone's latest state (NaN before the first).
  double last_time(int drone) const;
  /// Latest state of a drone (nullptr before the first).
  const comm::StateMsg* last_state(int drone) const;
  int num_drones() const noexcept { return static_cast<int>(last_.size()); }

  /// The record: series start at t = 0 at the start position (a drone rests
  /// there until its first state), the drone-pair truth runs, the earliest
  /// failure is kept; a physical failure cuts every series at its time.
  /// `replan_ms` / `core_replans` come from the nodes' own reports.
  TrialRecord finish(std::vector<double> replan_ms = {}, int core_replans = 0);

 private:
  struct Fail {
    Failure failure;
    double t;
    int drone, other;
    Vec3 where;
    std::string detail;
  };
  void consider(std::optional<Fail>& slot, Fail f);
  StateRecorderConfig config_;
  double body_radius_;
  TruthChecker truth_;
  TrialRecord rec_;
  std::vector<std::optional<comm::StateMsg>> last_;
  std::optional<Fail> physical_, lost_;
  std::optional<spline::UniformBSpline> core_;
  std::uint32_t core_version_ = 0;
  double next_core_sample_ = 0.0;
  double min_clear_;
};

}  // namespace vcore::sim
