#pragma once
/// @file scenario.hpp
/// The scenario file (format: docs/scenarios.md, "Scenario file") as a
/// value type, its YAML loader and the command-line overrides.
///
/// Loading is two steps: read_scenario() turns YAML into a Scenario (types,
/// shapes, required fields, unknown keys, the line of every node), then
/// validate() checks the values (ranges, counts, starts and goals against
/// bounds and obstacles). parse_scenario() and load_scenario() do both.
/// Either step's error names the file, the line and the field.
///
/// Every key of the format is here under the name it has in the file
/// (nested structs follow the nesting of the YAML). Defaults are the
/// documented ones, the paper's section IV-A values where the paper gives
/// one. Keys beyond the base format are marked "(extension)" ("(ext.)" in
/// docs/scenarios.md). A key the loader does not know is an error naming
/// the key and its line, so a typo is never silently ignored.
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vcore/core/paper.hpp"
#include "vcore/core/error.hpp"
#include "vcore/core/types.hpp"
#include "vcore/sim/world_spec.hpp"

namespace vcore::sim {

/// A scenario (or command-line flag) is invalid. what() reads
/// "FILE:LINE: FIELD: MESSAGE" so a user can jump to it.
class ScenarioError : public vcore::Error {
 public:
  /// @param file  scenario file name ("<command line>" for flags)
  /// @param line  1-based line in `file`, 0 when unknown (e.g. a flag)
  /// @param field dotted path of the field, e.g. "swarm.max_speed[2]"
  ScenarioError(std::string file, int line, std::string field, std::string message);
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  int line_;
  std::string field_;
  std::string message_;
};

/// `swarm`. N = start.size() drones.
struct SwarmSpec {
  Vec3List start;  ///< p_i(t_s) [m] (required, N >= 1 rows)
  /// `goal_offset` when given (goal_i = start_i + offset); exactly one of
  /// goal_offset / goals is required.
  std::optional<Vec3> goal_offset;
  /// Resolved goals, one per drone: from `goals`, or start + goal_offset. [m]
  Vec3List goals;
  /// Resolved per-drone maximum speed (file: scalar or one per drone) [m/s], > 0.
  std::vector<double> max_speed;
  double max_acc = 3.0;      ///< [m/s^2], > 0
  double body_radius = 0.2;  ///< [m], > 0
  int size() const noexcept { return static_cast<int>(start.size()); }
};

/// `core`: the virtual core (paper section III-B).
struct CoreSpec {
  /// Virtual core cruise speed [m/s], > 0. Default (when the file omits it):
  /// the smallest swarm.max_speed; always resolved after loading.
  double speed = 1.5;
  bool speed_given = false;   ///< the file set core.speed explicitly
  double radius_margin = paper::kRadiusMargin; ///< R = xi_max + radius_margin [m], > 0
};

/// `sensor`: forward depth camera facing the direction of flight.
struct SensorSpec {
  double fov_h_deg = 87.0;  ///< fov_deg[0], horizontal, in (0, 180) [deg]
  double fov_v_deg = 58.0;  ///< fov_deg[1], vertical, in (0, 180) [deg]
  double range = 5.0;       ///< max depth [m], > 0
  double rate_hz = 15.0;    ///< frames per second, > 0
  /// (extension) angular ray spacing of the simulated camera in map cells at
  /// full range, > 0 (see sensing.hpp for the default's reasoning).
  double ray_spacing_cells = 3.0;
  /// (extension) the camera looks toward where the drone will be this long
  /// ahead on the trajectory it flies (EGO-Swarm's trajectory server points
  /// the yaw 1 s ahead); 0 = along the current velocity [s], in [0, 5].
  double yaw_look_ahead_s = 1.0;
  /// (extension) the camera also detects the other drones in its field of
  /// view, within range and not hidden behind an obstacle, and hands each
  /// agent a sighting (true position and velocity, agent::Agent::on_sighting)
  /// every frame: a drone whose radio is stale or silent is still avoided.
  /// Off by default (the paper's drones know of each other by radio only).
  bool detect_drones = false;
};

/// `comms`: the in-process bus.
struct CommsSpec {
  double latency_ms = 0.0;  ///< one-way latency [ms], >= 0
  double drop_rate = 0.0;   ///< per message and receiver, in [0, 1]
  /// Beyond this distance a message is not delivered [m], > 0; absent = unlimited.
  std::optional<double> range_m;
  /// Each drone's clock runs ahead of the shared one by an offset drawn
  /// uniformly in [-clock_skew_ms, clock_skew_ms] from the trial seed [ms], >= 0.
  double clock_skew_ms = 0.0;
};

/// One entry of `faults`: drone `drone` fails at shared time `at`.
struct FaultSpec {
  enum class Kind {
    kSilent,  ///< from `at` sends and receives nothing; flies on its own plan and map
    kDown,    ///< at `at` leaves the world (removed; nothing more from it)
  };
  int drone = 0;     ///< 0 .. N-1, at most one fault per drone
  double at = 0.0;   ///< [s], finite, >= 0
  Kind kind = Kind::kSilent;
};
/// "silent" / "down".
const char* to_string(FaultSpec::Kind k) noexcept;

/// `planner.lambda`: weights of the paper's cost (eq. 3).
struct LambdaSpec {
  double smooth = paper::kLambdaSmooth;  ///< lambda_s
  double feasibility = paper::kLambdaFeasibility;  ///< lambda_d
  double collision = paper::kLambdaCollision;  ///< lambda_c
  double swarm = paper::kLambdaSwarm;  ///< lambda_w
  double core = paper::kLambdaCore;  ///< lambda_v
};

/// `planner`: paper symbols; defaults = the paper's values.
struct PlannerSpec {
  LambdaSpec lambda;
  double large_obstacle_delta = paper::kLargeObstacleDelta;  ///< delta [m], > 0
  double deviation_tau = paper::kDeviationTau;   ///< tau [m], > 0
  double check_horizon = paper::kCheckHorizon;   ///< T_d [s], > 0
  bool speed_allocation = true;       ///< dynamic maximum speed allocation on/off
  /// (extension) allocation switches on this long after the start [s], >= 0 (E1 uses 2).
  double speed_allocation_start = 0.0;
  bool large_obstacle_handling = true;
  /// (extension) CPU-time budget of one local replan [ms], > 0 (opt::PlannerConfig::time_budget_ms).
  double time_budget_ms = 2.0;
  /// (extension) What time_budget_ms counts: `work` (the default here) the
  /// planner's own count of its work (opt::BudgetClock::kWork), so that a
  /// trial is the same on every run and machine; `cpu` the replan's CPU
  /// time, as on a flying drone (kCpuTime; a budget-limited trial then
  /// depends on the machine's speed and load).
  std::string budget_clock = "work";
  /// `vcore` (ours, every addition on) or `paper` (the method as the paper
  /// writes it: every addition off); agent::Profile.
  std::string profile = "vcore";
  /// (extension) `additions: {name: bool, ...}`: single switches of
  /// agent::Additions over the profile, by field name, in file order.
  std::vector<std::pair<std::string, bool>> additions;
  /// (extension) `policy: {name: value, ...}`: fields of agent::AgentPolicy
  /// (the agent's own constants) by name, in file order.
  std::vector<std::pair<std::string, double>> policy;
};

/// (extension) `sim`: simulation step and tracking model.
struct SimSpec {
  double dt = 0.01;           ///< simulation step [s], > 0
  double tracking_lag = 0.0;  ///< first-order tracking lag time constant [s], >= 0 (0 = perfect)
};

/// A whole scenario file.
struct Scenario {
  std::string name;           ///< default: file name without directory and extension
  std::uint64_t seed = 1;     ///< base seed; trial k uses seed + k
  int trials = 1;             ///< >= 1
  std::string method = "vcore";  ///< not validated here (the runner knows the methods)
  double time_limit = 120.0;  ///< simulated seconds per trial, > 0
  WorldSpec world;
  SwarmSpec swarm;
  CoreSpec core;
  SensorSpec sensor;
  CommsSpec comms;
  std::vector<FaultSpec> faults;  ///< `faults`, in file order
  PlannerSpec planner;
  SimSpec sim;

  std::string file;  ///< file name given to the loader (for later error messages)
  /// 1-based line of every node that was present in the file, by dotted path
  /// ("swarm.max_speed", "swarm.start[2]", "world.obstacles[0].radius", ...).
  std::map<std::string, int> lines;
  /// Line of `field`, or of its nearest present parent, or 0.
  int line_of(const std::string& field) const;
  /// Throw a ScenarioError about `field` at its line (for checks done later,
  /// e.g. the runner refusing an unknown method).
  [[noreturn]] void fail(const std::string& field, const std::string& message) const;
};

/// Step 1: YAML text to a Scenario, without checking the values (a radius
/// of 0 is read as 0). Throws ScenarioError for YAML syntax, a wrong type or
/// shape (a text where a number belongs, a list of the wrong length), a
/// missing required field or an unknown key (never a yaml-cpp exception).
/// `file_name` is used for messages and for the default name.
Scenario read_scenario(const std::string& yaml_text, const std::string& file_name);
/// read_scenario() then validate(). Throws ScenarioError.
Scenario parse_scenario(const std::string& yaml_text, const std::string& file_name);
/// Read and parse a file; a missing/unreadable file is a ScenarioError (line 0).
Scenario load_scenario(const std::string& path);

/// Command-line flags that override the file (docs/scenarios.md, "Command line").
struct Overrides {
  std::optional<int> trials;            ///< --trials N, >= 1
  std::optional<std::uint64_t> seed;    ///< --seed S
  std::optional<std::string> method;    ///< --method NAME
  /// --speed V: sets every drone's max_speed and core.speed to V [m/s], > 0
  std::optional<double> speed;
};

/// Apply the flags; an impossible value throws ScenarioError with file
/// "<command line>", line 0 and field "--trials" / "--speed".
void apply_overrides(Scenario& scenario, const Overrides& overrides);

/// Step 2: check every value of a Scenario: each field's range (the ones
/// docs/scenarios.md gives), counts (one goal and speed per drone, faults of
/// drones that exist) and the cross-field rules (starts and goals inside
/// the bounds and clear of the fixed obstacles, starts 2 body radii apart).
/// parse_scenario calls it; call it again after editing a Scenario by hand.
/// Throws ScenarioError naming the field and its line (line_of).
void validate(const Scenario& scenario);

}  // namespace vcore::sim
