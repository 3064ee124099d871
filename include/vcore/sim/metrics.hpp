#pragma once
/// @file metrics.hpp
/// What one simulated trial measures and the aggregation over the trials of
/// a run (docs/scenarios.md, "What a trial measures").
///
/// The runner fills one TrialRecord per trial (executed motion of every
/// drone, the reference core, the truth checker's verdict, planner timings);
/// compute_metrics() turns it into a TrialMetrics (success, traj_length,
/// traj_time, e_dev of eq. 15, e_dev_centroid, 10 Hz series for plots) and
/// aggregate() turns the trials of a run into a Summary.
///
/// Every method is measured alike: the reference core is the virtual-core
/// trajectory planned at t = 0 from the centroids of the starts and goals
/// (eq. 1-2) at core.speed, also for baselines that have no core.
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "vcore/core/types.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::sim {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Executed motion of one drone, one sample per simulation step.
/// Times strictly increasing (repeated times are tolerated and skipped).
struct DroneSeries {
  std::vector<double> t;  ///< s, shared simulation clock
  Vec3List position;      ///< m, same length as t
  Vec3List velocity;      ///< m/s, same length as t, or empty (then finite differences are used)
};

/// Why a trial failed (docs/scenarios.md, "What a trial measures").
/// to_string() gives the names used in results.json: "none",
/// "obstacle_collision", "drone_collision", "out_of_bounds", "timeout",
/// "planner_error".
enum class Failure { kNone, kObstacleCollision, kDroneCollision, kOutOfBounds, kTimeout, kPlannerError };
const char* to_string(Failure f) noexcept;
std::ostream& operator<<(std::ostream& os, Failure f);
/// Inverse of to_string; @throws InvalidArgument for an unknown name.
Failure failure_from_string(const std::string& name);

/// Something to mark in the top-view plot (a collision, leaving the bounds, ...).
struct TrialEvent {
  double t = 0.0;                ///< s
  int drone = -1;                ///< drone index, -1 when not one drone's
  int other = -1;                ///< the other drone of a drone collision, else -1
  Vec3 position = Vec3::Zero();  ///< m, where it happened
  std::string kind;              ///< e.g. "obstacle_collision" (to_string(Failure)) or free text
};

/// A fault of one drone during a trial (scenario `faults`).
struct TrialFault {
  int drone = 0;
  double at = 0.0;           ///< s, shared clock
  std::string kind;          ///< "silent" or "down"
};

/// A named counter of the trial's links and message handling (summed over
/// the drones): "sent", "delivered", "dropped", "muted", "accepted",
/// "refused.<reason>", "trajectory_resends", "core_relays", ...
using Counters = std::vector<std::pair<std::string, std::uint64_t>>;

/// Vertical cylinder standing on z = 0 (plot dump of the true world).
struct PlotCylinder {
  Vec2 center = Vec2::Zero();  ///< m, (x, y)
  double radius = 0.0;         ///< m
  double height = 0.0;         ///< m
};
/// Box rotated about z by yaw_deg (plot dump of the true world).
struct PlotBox {
  Vec3 center = Vec3::Zero();  ///< m
  Vec3 size = Vec3::Zero();    ///< m, full edge lengths before the yaw
  double yaw_deg = 0.0;        ///< deg, about +z
};
/// The true shapes of one trial (after jitter and generators), for plots only.
struct PlotWorld {
  Vec3 bounds_min = Vec3::Zero();  ///< m
  Vec3 bounds_max = Vec3::Zero();  ///< m
  std::vector<PlotCylinder> cylinders;
  std::vector<PlotBox> boxes;
};

/// Everything the runner records about one trial.
struct TrialRecord {
  int trial = 0;               ///< k: the trial index of the run
  std::uint64_t seed = 0;      ///< seed + k, the trial's seed
  std::string method;          ///< e.g. "vcore", "ego_swarm"
  double speed = 0.0;          ///< m/s, the core speed of the run (the tables' "speed" column)
  double start_time = 0.0;     ///< s, t_s: the instant the trial starts (traj_time counts from it)

  std::vector<DroneSeries> drones;  ///< executed motion, one per drone, every sim step
  Vec3List goals;                   ///< m, one per drone
  Vec3List formation_offsets;       ///< m, drone i's start minus the reference core's start position

  /// Reference core planned at t_s from the centroids (eq. 1-2) at core.speed.
  /// Its domain [start_time(), end_time()] is the e_dev sampling window.
  spline::UniformBSpline reference_core;

  Failure failure = Failure::kNone;  ///< set by the runner (truth checker / planner)
  double failure_time = kNaN;        ///< s, when the failure happened (NaN when none)
  std::string failure_detail;        ///< free text, e.g. "drone 2 vs cylinder 17"

  double min_obstacle_clearance = kNaN;    ///< m, from the truth checker (as it defines it)
  double min_inter_drone_distance = kNaN;  ///< m, from the truth checker

  std::vector<double> replan_ms;    ///< ms CPU time of the planning thread, one per drone replan
  std::vector<double> solution_ms;  ///< ms CPU, one per large-obstacle solution (critical-path compute)
  std::vector<double> solution_wall_ms;  ///< ms wall clock of the same critical paths
  /// ms, the part of each solution_ms before the drones' own ALAS + replan
  /// (detection, boundary search, core re-plans).
  std::vector<double> solution_chain_ms;
  double solution_latency_s = 0.0;  ///< s simulated, message latency on those critical paths, summed
  int core_replans = 0;             ///< how many times the virtual core trajectory was re-planned
  int failed_replans = 0;           ///< replans that returned no usable plan, all drones
  /// Faulted drones (exempt from the goal condition, not from collisions
  /// while they are in the world). A `down` drone's series ends at its fault.
  std::vector<TrialFault> faults;
  std::vector<double> clock_offsets;  ///< s, each drone's clock offset (comms.clock_skew_ms)
  Counters counters;                  ///< links and messages, in a stable order

  double time_limit = 120.0;    ///< s of simulated time allowed (from t_s)
  double goal_tolerance = 0.5;  ///< m, "within 0.5 m of its goal"

  // ---- optional, for plots only ----
  DroneSeries actual_core;  ///< the virtual core the planners actually used (empty for baselines)
  std::vector<TrialEvent> events;  ///< collisions etc. to mark
  PlotWorld world;                 ///< the true shapes
};

/// How compute_metrics samples.
struct MetricsConfig {
  double sample_rate_hz = 10.0;  ///< Hz, eq. 15 samples and plot series (documented: 10 Hz)
  /// m/s: below this the reference core counts as at rest and u keeps the
  /// last direction of motion (before the first motion: the first one).
  double rest_speed = 1e-6;
  void validate() const;  ///< @throws ConfigError
};

/// 10 Hz series of one trial for the plots (grid t_n = t_s + n / rate over the whole record).
struct TrialSeries {
  std::vector<double> t;           ///< s
  Vec3List reference_core;         ///< m, reference core position at t (held at its end)
  std::vector<Vec3List> position;  ///< [drone][n] m (held at the last sample after the record ends)
  std::vector<std::vector<double>> speed;  ///< [drone][n] m/s
  std::vector<std::vector<double>> e_dev;  ///< [drone][n] m, |u . (p_des - p)| (eq. 7 at t)
  std::vector<std::vector<double>> lag;    ///< [drone][n] m, signed u . (p_des - p): > 0 behind
  double core_end_time = kNaN;             ///< s, where the e_dev window ends
  Vec3List actual_core;                    ///< m, the record's actual core at t (empty for baselines)
  std::vector<TrialEvent> events;          ///< copied from the record
  PlotWorld world;                         ///< copied from the record
  Vec3List goals;                          ///< copied from the record
};

/// The figures of one trial (docs/scenarios.md, "What a trial measures").
struct TrialMetrics {
  int trial = 0;
  std::uint64_t seed = 0;
  std::string method;
  double speed = 0.0;  ///< m/s
  int num_drones = 0;

  /// Every drone without a fault within goal_tolerance before time_limit,
  /// and no failure (collisions count for faulted drones too while they fly).
  bool success = false;
  Failure failure = Failure::kNone;  ///< record's failure, or kTimeout derived here
  double failure_time = kNaN;
  std::string failure_detail;

  double traj_length = kNaN;  ///< m, executed path length, mean over drones (whole record)
  /// s: first instant (from t_s) at which every drone is within goal_tolerance
  /// of its goal, interpolated between samples; NaN if never.
  double traj_time = kNaN;
  std::vector<double> arrival_time;  ///< s from t_s, per drone: first entry into its goal ball (NaN: never)
  double e_dev = kNaN;               ///< m, eq. 15 against the reference core
  double e_dev_centroid = kNaN;      ///< m, eq. 15 against the actual centroid (shape only)
  /// m, eq. 15 against the core the swarm agreed at each moment, sampled
  /// until the last drone arrives (see compute_metrics).
  double e_dev_core = kNaN;
  std::vector<double> e_dev_core_per_drone;      ///< m
  int e_dev_core_samples = 0;                    ///< its M
  std::vector<double> e_dev_per_drone;           ///< m, eq. 15's inner mean per drone
  std::vector<double> e_dev_centroid_per_drone;  ///< m
  int e_dev_samples = 0;                         ///< M of eq. 15

  double min_obstacle_clearance = kNaN;    ///< m (copied)
  double min_inter_drone_distance = kNaN;  ///< m (copied)
  std::vector<double> replan_ms;           ///< ms (copied)
  std::vector<double> solution_ms;         ///< ms (copied)
  std::vector<double> solution_wall_ms;    ///< ms (copied)
  std::vector<double> solution_chain_ms;   ///< ms (copied)
  double solution_latency_s = 0.0;         ///< s (copied)
  int core_replans = 0;                    ///< (copied)
  int failed_replans = 0;                  ///< (copied)
  std::vector<TrialFault> faults;          ///< (copied)
  std::vector<double> clock_offsets;       ///< s (copied)
  Counters counters;                       ///< (copied)
  /// Per drone: "arrived", "not_arrived", "down" (removed by its fault), or
  /// the failure it caused ("obstacle_collision", "drone_collision",
  /// "out_of_bounds", "planner_error").
  std::vector<std::string> outcome;
  /// s: the longest time any drone that had not yet arrived (not yet
  /// entered its goal ball) spent below kStallSpeed, from the samples.
  double max_stall_s = 0.0;

  TrialSeries series;  ///< 10 Hz plot series
};

/// m/s: a drone slower than this counts as stalled (max_stall_s).
inline constexpr double kStallSpeed = 0.1;

/// Compute the documented figures of one trial.
/// e_dev (eq. 15): e_bar = 1/(N M) sum_i sum_n |u(t_n) . (c(t_n) + o_i - p_i(t_n))| with
/// t_n = t_s + n / rate, n = 0..M-1, the reference core's domain [t_s, t_e]
/// (t_e included when on the grid), c the reference core, o_i the formation
/// offset, u = c'(t_n)/|c'(t_n)| (the last nonzero direction while at rest,
/// the first one before it moves; a core that never moves: the full distance |p_des - p|).
/// A drone's position after its record ends is held (it rests where it stopped).
/// e_dev_centroid: the same u and samples, c replaced by the actual centroid
/// of the drones and o_i by the offsets minus their mean.
/// e_dev_core: eq. 15 with c the core the swarm actually agreed at each
/// moment (record.actual_core, as its first drone in the world held it;
/// the reference core, held at its end, for a method without a core), u its
/// direction of motion (central difference over one sample), sampled from
/// the start until the last drone without a fault arrived (or its record
/// ended): a re-planned core round a wall, and the whole flight.
/// @throws InvalidArgument for an inconsistent record (sizes, empty series, non-finite values).
TrialMetrics compute_metrics(const TrialRecord& record, const MetricsConfig& config = {});

/// Median / p99 / max of a sample set (nearest-rank p99); NaN when count == 0.
struct Stats {
  double median = kNaN;
  double p99 = kNaN;
  double max = kNaN;
  double mean = kNaN;
  int count = 0;
};
/// Median (mean of the two middle values for even counts), p99 (nearest rank: the
/// ceil(0.99 n)-th smallest), max and mean. Non-finite values are ignored.
Stats stats_of(std::vector<double> values);

/// Aggregates of a run (docs/scenarios.md, "Aggregates over the trials of a
/// run"): success_rate over all trials, every other figure the mean over the
/// successful trials (count given).
struct Summary {
  std::string method;
  double speed = 0.0;          ///< m/s (of the first trial)
  int trials = 0;              ///< all trials
  int successful = 0;          ///< trials the means are taken over
  double success_rate = 0.0;   ///< successful / trials (0 when trials == 0)
  double traj_length = kNaN;   ///< m, mean over successful
  double traj_time = kNaN;     ///< s, mean over successful
  double e_dev = kNaN;         ///< m, mean over successful
  double e_dev_centroid = kNaN;
  double e_dev_core = kNaN;    ///< m, mean over successful
  std::vector<double> e_dev_per_drone;  ///< m, mean over successful (empty if drone counts differ)
  double min_obstacle_clearance = kNaN;      ///< m, mean over successful
  double min_inter_drone_distance = kNaN;    ///< m, mean over successful
  double worst_obstacle_clearance = kNaN;    ///< m, min over ALL trials
  double worst_inter_drone_distance = kNaN;  ///< m, min over ALL trials
  double core_replans = kNaN;                ///< mean over successful
  double solution_latency_s = kNaN;          ///< s, mean over successful
  Stats replan_ms;    ///< over every replan of the successful trials
  Stats solution_ms;  ///< CPU, over every solution of the successful trials (p99 unused)
  Stats solution_wall_ms;  ///< wall clock, the same solutions (p99 unused)
  Stats max_stall_s;     ///< s, over ALL trials (one value per trial; p99 unused)
  Stats failed_replans;  ///< over ALL trials (one value per trial; p99 unused)
  /// Failure counts by reason, in enum order, only reasons that occurred.
  std::vector<std::pair<Failure, int>> failures;
  /// Every trial's counters summed by name, over ALL trials (first-seen order).
  Counters counters;
  /// Drones without a fault of trials with faults that arrived / all such drones, over ALL trials.
  int unfaulted_arrived = 0, unfaulted_drones = 0;
};

/// Aggregate a run. Order-independent: trials are sorted by index first, so
/// the result does not depend on the order the runner finished them in.
Summary aggregate(const std::vector<TrialMetrics>& trials);

}  // namespace vcore::sim
