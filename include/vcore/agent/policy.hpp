#pragma once
/// @file policy.hpp
/// The agent's own policy: every constant of how the agent runs the
/// paper's modules (when it detects, how long a search lives, how it
/// retries, when it gives a guide point up), with its unit, its default and
/// the reason for that default. None of these is a value of the paper
/// (the paper gives none of them); the paper's values live in the module
/// configs (opt::PlannerConfig, formation::CoreConfig,
/// formation::SpeedAllocationConfig, obstacle::DetectorConfig) and in
/// AgentConfig's paper fields. Scenario files set any of them under
/// `planner.policy` (docs/scenarios.md), by the names of policy_fields().
#include <string>
#include <vector>

namespace vcore::agent {

struct AgentPolicy {
  // Section III, large obstacles.
  /// Alg. 1 runs along the core this often [s], > 0. About 0.2 ms a run;
  /// at 2 m/s the swarm moves 0.5 m between runs, well inside the camera's
  /// 5 m range.
  double detection_period = 0.25;
  /// A boundary search ends unresolved this long after its initiation [s],
  /// > 0 (search::BoundarySearchConfig::search_timeout; the FSM's own
  /// default is 3 s): at 2 m/s a 3 s lifetime let the swarm reach the wall
  /// before the unresolved outcome was acted on (docs/experiments.md, E4).
  double search_lifetime = 0.6;
  /// An activated drone that has not answered its local search within this
  /// [s] counts as "no gap" (search::BoundarySearchConfig::local_search_timeout),
  /// > 0 and <= search_lifetime: half the lifetime, so the search can still
  /// move on to the drone beyond it.
  double local_search_timeout = 0.3;
  /// No new detection for this long after a core re-plan, an applied
  /// resolution or an unresolved search [s], >= 0: the map needs a moment
  /// to show the re-planned core's way round, and a detection before that
  /// meets the same wall again. Chosen by hand (not tuned).
  double search_cooldown = 1.0;
  /// The core's speed factor after an unresolved search, in (0, 1]
  /// (Additions::slow_core_after_unresolved): the paper slows the swarm
  /// there ("this planning is not globally optimal and is in close
  /// proximity to the large obstacle") without a factor. Chosen by hand.
  double unresolved_speed_factor = 0.6;
  /// An ALAS guide point is given up this long after the core passes g_c
  /// (its time t_c) [s], > 0, ...
  double guide_lifetime = 3.0;
  /// ... or once the drone is within this distance [m] (>= 0) of passing it
  /// along the core's direction: the guide point only leads round the end.
  double guide_pass_distance = 0.5;
  /// ALAS: guide points at least this far apart [m], > 0 (two body
  /// diameters plus the inflation at the defaults).
  double alas_min_separation = 1.0;
  /// ALAS scale s at most this (Additions::alas_at_core), > 0: 1 = the
  /// guide formation never wider than the formation itself (the paper's s
  /// is unbounded).
  double alas_scale_max = 1.0;

  // Section II, the local replan.
  /// The start state of a replan is taken on the current trajectory while
  /// the drone is within this of it [m], > 0 (a smooth hand-over, as
  /// EGO-Swarm's); farther off, the odometry.
  double hand_over_distance = 0.5;
  /// The first retry after a failed plan waits this long [s], > 0; every
  /// further failure doubles it, up to replan_period.
  double retry_backoff = 0.1;
  /// A drone braking down to a lowered speed limit replans this often [s],
  /// > 0: one step of the braking per replan.
  double braking_step = 0.2;
  /// The allocated speed limit changes only by more than this fraction of
  /// max_speed, >= 0 (no replan for a change the flight would not show).
  double allocation_hysteresis = 0.02;
  /// Failed plans in a row after which J_v is dropped (Additions::drop_core_term), >= 1.
  int core_term_drop_after = 2;
  /// Failed plans in a row after which a hovering drone plans to an escape
  /// point (Additions::escapes), >= 1.
  int escape_after = 3;

  // Progress and delivery.
  /// "Progress" toward the goal is coming this much closer than ever before [m], > 0.
  double progress_distance = 0.5;
  /// A detour being followed is re-checked this often [s], > 0.
  double detour_check_period = 0.5;
  /// Failed plans in a row after which the drone searches a detour to its
  /// goal at once, not only after progress_timeout without progress
  /// (Additions::detours), >= 1. Measured (docs/experiments.md, "Detours
  /// after failed plans"): in the dense forest the slot or the straight line
  /// leads into a pocket the local planner cannot leave, and waiting 6 s for
  /// the no-progress detour lost most trials.
  int detour_after_failures = 2;
  /// ... and at most once per this long while the plans keep failing [s], > 0.
  double detour_search_period = 1.0;
  /// Distance the detour's A* keeps beyond the map's inflation [m], >= 0:
  /// the optimizer (soft clearance 0.5 m) cannot fly gaps the inflated map
  /// only just keeps open. In the dense forest (280 trunks) one drone alone
  /// made 85 % of 20 trials with 0.15 m, 100 % with 0.1 m and 85 % with
  /// 0.05 m (docs/experiments.md, "Detours after failed plans").
  double detour_clearance = 0.1;
  /// A fresh neighbour's position on its trajectory is added to its trail
  /// this often [s], > 0 (Additions::trails); the trail keeps points one
  /// detour cell (0.2 m) apart.
  double trail_period = 0.1;
  /// A drone without a core plans its own core_wait_timeout plus this per
  /// id after the core planner [s], >= 0, so that one drone goes first.
  double core_wait_stagger = 0.25;
  /// A drone that hears nobody flies this far above (or below) its goal's
  /// altitude [m], > 0 (Additions::lost_link_layer): the lost-link rule of
  /// crewed aviation, vertical separation where the radio gives none. Two
  /// body diameters at the default 0.2 m radius; the others, which keep
  /// avoiding it at its slot (AgentConfig::lost_margin), stay at theirs.
  /// In the silent-drone runs (docs/experiments.md, "Links and faults")
  /// every collision was between the silent drone and one beside or behind
  /// it, outside both cameras' fields of view.
  double lost_link_altitude_offset = 0.8;
  /// ... once it has heard none of the others for this long [s], > 0: three
  /// re-broadcast periods (AgentConfig::rebroadcast_period 0.5 s), so that
  /// at 30 % loss all three of E3's others fall quiet together about once
  /// in 10^4 windows. Until 2026-12-24 it waited for neighbour_lost_age
  /// (4 s), and most collisions of the silent-drone runs came 1.3-3.3 s
  /// after the drone fell silent (docs/experiments.md, "Links and faults").
  double lost_link_age = 1.5;
  /// ... and leaves the layer only within this horizontal distance of its
  /// goal [m], > 0, to come down onto it: with the final approach begun a
  /// planning horizon out, most of the remaining collisions of the
  /// silent-drone runs were the descent onto a neighbour near the goals.
  double lost_link_descent_radius = 1.0;
  /// ... and while more than a tenth of the offset off its layer, climbs
  /// (or sinks) to it within this far along its way [m], > 0: its local
  /// goal is on the layer this far ahead instead of a planning horizon out.
  /// With the layer only at the horizon's end, each replan climbed a
  /// fraction of the way and the drone took 10 s to rise 0.55 m (E3, drone
  /// 1 silent from 3 s, seed 17: still 0.35 m above a neighbour when they
  /// met). 2.5 m: 0.8 m of climb at 1.5 m/s in under 2 s, well inside a_max.
  double lost_link_climb_distance = 2.5;
  /// Spacing of the points a quiet neighbour is avoided at along its last
  /// trajectory [m], > 0 (Additions::quiet_paths): below the 0.5 m
  /// conflict distance, so that no stretch of it is left out.
  double quiet_path_spacing = 0.4;

  /// Throws ConfigError naming the field (AgentPolicy.NAME).
  void validate() const;
};

/// One named field of AgentPolicy, for scenario files and error messages.
struct PolicyField {
  const char* name;
  double AgentPolicy::*real = nullptr;  ///< a real field, or ...
  int AgentPolicy::*count = nullptr;    ///< ... a count
  double min;                           ///< lower bound
  bool min_open;                        ///< the bound itself is refused
  const char* unit;
};
/// Every field, in declaration order.
const std::vector<PolicyField>& policy_fields();
/// The value `v` for field `f`: empty when allowed, else why not (for
/// example "must be > 0"). Upper bounds between fields are checked by
/// AgentPolicy::validate.
std::string policy_value_error(const PolicyField& f, double v);
/// Set the field named `name` to `v` (a count truncated to int); false
/// for an unknown name. Checks nothing: see policy_value_error / validate.
bool set_policy_field(AgentPolicy& p, const std::string& name, double v);

}  // namespace vcore::agent
