#pragma once
/// @file agent.hpp
/// One drone's planner: the integrator's entry point. Ties the modules
/// together behind a step API. Odometry, map and messages in; trajectory,
/// outgoing messages, status and timings out. No threads, no clock, no I/O:
/// time is an argument of every call.
///
///   vcore::agent::Agent agent(config, my_id, map);
///   agent.on_message(msg, now);     // anything from the transport
///   agent.on_odometry(state, now);  // position, velocity, acceleration
///   auto r = agent.step(now);       // plan / replan when due
///   // r.trajectory: new B-spline to execute (if any); r.outbox: to publish
#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "vcore/agent/policy.hpp"
#include "vcore/comm/messages.hpp"
#include "vcore/comm/validate.hpp"
#include "vcore/core/paper.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/speed_allocation.hpp"
#include "vcore/map/occupancy_map.hpp"
#include "vcore/obstacle/detector.hpp"
#include "vcore/opt/local_planner.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::agent {

/// How a drone keeps (or does not keep) formation.
enum class FormationMode {
  kVirtualCore,  ///< the paper: core penalty J_v (eq. 4-6) + speed allocation (eq. 7-10)
  kLaplacian,    ///< EGO-formation-style baseline: normalized-Laplacian formation cost
  kNone,         ///< EGO-Swarm-style baseline: every drone to its own goal
};
const char* to_string(FormationMode m) noexcept;

/// Our additions to the paper's method (docs/architecture.md, "The agent's
/// step"), each on its own switch, all on by default; Profile::kPaper
/// switches every one off (the method as the paper writes it). The
/// counter each one feeds (AgentStats) is named after the field.
struct Additions {
  /// Plans without J_v after two failed plans in a row, on a detour or an
  /// escape (core_term_dropped).
  bool drop_core_term = true;
  /// A second plan without J_v when the first exceeded v_max / a_max
  /// (core_term_dropped_limits).
  bool drop_core_term_on_limits = true;
  /// After two failed plans the initial guess follows the core's path (core_path_guides).
  bool core_path_guides = true;
  /// A collision-free kept trajectory that comes too close to a neighbour
  /// is given up for a stop (conflict_stops).
  bool conflict_stops = true;
  /// A boundary search nobody resolved re-plans the core at 0.6x its speed
  /// (unresolved_searches counts the searches either way); off: full speed.
  bool slow_core_after_unresolved = true;
  /// The drone that slowed the core re-plans it at full speed once every
  /// drone it knows of is past the obstacle (beyond the detour's far-side
  /// point) and the full-speed core to the goal meets no large obstacle on
  /// its map (core_speed_restores); nothing to restore without the slow-down.
  bool restore_core_speed = true;
  /// Every retry changes the problem: another topology first, the horizon
  /// 1 / 0.6 / 0.35 of itself (varied_retries); off: the same request again.
  bool varied_retries = true;
  /// A drone hovering after three failures plans to an escape point
  /// (escapes), and its plans may cross the inflation's edge it is caught
  /// on (opt::PlanRequest::leave_edge; edge_exits).
  bool escapes = true;
  /// No progress for progress_timeout: a coarse A* detour to the goal
  /// (detours, detour_avoids).
  bool detours = true;
  /// Failed replans double the CPU budget, up to plan_budget_growth_max (grown_budgets).
  bool budget_growth = true;
  /// The local planner's further initial guesses when the first is blocked
  /// (detours past the obstacle, over / under, the A* path:
  /// opt::PlannerConfig::topology, retry_with_astar_guess; other_topologies).
  bool topologies = true;
  /// Speed allocation: sigma that closes the along-track gap in T_d and
  /// keeps the current limit within tau (formation::SigmaRule::kCloseGap,
  /// WithinTolerance::kKeepCurrent); off: eq. 9-10 literally (kPaper,
  /// kRestoreNominal). mu_max / mu_min are ours in both (the paper gives none).
  bool close_gap_sigma = true;
  /// ALAS guide points centred on the core at g_c, scale at most 1,
  /// positions at now; off: eq. 11-14 literally (g_i = s S_phi(i) + d with
  /// its own translation d, s unbounded above, positions p_i(t_c) on the
  /// drones' trajectories). guides counts the guide points either way.
  bool alas_at_core = true;
  /// A re-planned core rounds the obstacle's end: besides g_c it passes a
  /// point level with g_c on the approach side and one R beyond it on the
  /// far side (core_roundings); off: g_c alone, as section III-C.
  bool round_obstacle_ends = true;
  /// A drone that hears none of the others for AgentPolicy::lost_link_age (its own
  /// radio is the likely fault: the others still hear each other) flies
  /// the rest of its way, until it is above its goal
  /// (AgentPolicy::lost_link_descent_radius), on a separation layer
  /// AgentPolicy::lost_link_altitude_offset above its goal's altitude
  /// (below when the altitude band has no room above) and comes back down
  /// when it hears them again (lost_link_layers); off: it flies at the
  /// formation's altitude, seen only by their cameras.
  bool lost_link_layer = true;
  /// While the drone flies on the layer it avoids the others on their
  /// last trajectories without the stale allowances or their laid-out
  /// paths (the allowances, growing to stale_margin_max, froze a silent
  /// drone where the others, not hearing it, flew into it), and climbs
  /// rather than escaping; a drone not heard for AgentPolicy::lost_link_age,
  /// until neighbour_lost_age, is avoided along its whole last trajectory
  /// from when it was last heard (static points
  /// AgentPolicy::quiet_path_spacing apart, conflict distance without
  /// margin): it may have stopped anywhere on it (quiet_paths); off: avoided
  /// where its trajectory says it is now, with the stale allowance.
  bool quiet_paths = true;
  /// The detour's A* takes unknown space where a fresh neighbour has flown
  /// (sampled from its trajectory every AgentPolicy::trail_period, cells of
  /// the detour lattice) at the cost of seen free space (opt::FreeHints):
  /// a way through the forest one drone has found is offered to the others
  /// (trail_detours); off: every drone explores on its own map alone.
  bool trails = true;
};

/// Which method: ours (every addition on) or the paper's as written.
enum class Profile { kVcore, kPaper };
const char* to_string(Profile p) noexcept;
/// The additions of a profile: kVcore all on, kPaper all off.
Additions additions_for(Profile p);
/// The switches by name (the field names above), in declaration order.
std::vector<std::pair<const char*, bool Additions::*>> addition_switches();

/// Everything an agent needs; every field has the paper's value as default
/// (vcore/core/paper.hpp). The module configs are composed as they are
/// (one tree: planner, core, allocation, detector, policy); the drone's
/// own limits max_speed / max_acc are the planner's and the core's (the
/// agent sets planner.max_vel, planner.max_acc and core.max_acc from
/// them); the boundary search's and ALAS's few settings are in policy.
struct AgentConfig {
  FormationMode mode = FormationMode::kVirtualCore;
  int num_drones = 1;                 ///< N of the swarm (messages from ids >= N are refused)
  Vec3List starts;                    ///< p_i(t_s) of every drone (the formation template), N rows
  Vec3List goals;                     ///< p_i(t_e) of every drone, N rows
  double max_speed = 1.5;             ///< v_i,max of this drone [m/s]
  double max_acc = 3.0;               ///< a_max [m/s^2]
  double radius_margin = paper::kRadiusMargin;    ///< R = xi_max + radius_margin [m] (section IV-A)
  double lambda_core = paper::kLambdaCore;  ///< lambda_v of eq. 6 (or the Laplacian weight for kLaplacian)
  /// The local planner (eq. 6, opt::PlannerConfig): lambda_s, lambda_d,
  /// lambda_c, lambda_w, the planning horizon (local goal distance, 7.5 m
  /// as EGO-Swarm's), the CPU budget per replan (time_budget_ms, 2 ms),
  /// the last-resort creep (off), ...; max_vel / max_acc: from max_speed / max_acc.
  opt::PlannerConfig planner;
  /// The virtual core (eq. 1-3, formation::CoreConfig): its cruise speed
  /// (speed, 1.5 m/s) and weights; max_acc: from max_acc.
  formation::CoreConfig core = [] {
    formation::CoreConfig c;
    c.speed = 1.5;  // the drones' default max_speed
    return c;
  }();
  /// Dynamic maximum speed allocation (eq. 7-10,
  /// formation::SpeedAllocationConfig): tau, T_d (check_horizon), the sigma
  /// rule (Additions::close_gap_sigma off selects the paper's).
  formation::SpeedAllocationConfig allocation;
  /// Large-obstacle detection (Alg. 1, obstacle::DetectorConfig): delta =
  /// large_threshold (4 m).
  obstacle::DetectorConfig detector;
  double replan_period = 1.0;         ///< replan at least this often [s]
  /// Our additions to the paper's method, each on its own switch.
  Additions additions;
  /// The agent's own constants (timings, retries, guide points), each
  /// named with its unit and reason (vcore/agent/policy.hpp).
  AgentPolicy policy;
  /// A plan that creeps along the A* path (opt::PlannerConfig::Creep, after
  /// failed plans) is replanned after this long [s] (> 0, <= replan_period):
  /// back to full speed as soon as an optimized plan fits again.
  double creep_replan_period = 0.5;
  double safety_check_period = 0.05;  ///< collision check of the current trajectory [s]
  double goal_tolerance = 0.3;        ///< "arrived" distance to the final goal [m]
  /// Drone-drone safety check (as EGO-Swarm's): a trajectory that comes
  /// closer than this to a neighbour's broadcast trajectory (centre to
  /// centre [m], > 0) within conflict_horizon is replanned; after a failed
  /// replan it is not kept but replaced by a braking trajectory.
  double conflict_distance = 0.6;
  double conflict_horizon = 1.5;      ///< [s], > 0
  bool speed_allocation = true;       ///< dynamic maximum speed allocation (section II-C)
  double speed_allocation_start = 0;  ///< first allowed allocation time after the first plan [s]
  double speed_allocation_period = 0.5;  ///< how often the allocation check runs [s]
  bool large_obstacle_handling = true;   ///< section III
  /// A drone that has not come 0.5 m closer to its goal for this long [s]
  /// searches a detour to the goal on its own map (coarse A*, unknown space
  /// free) and follows it; > 0. Covers dead ends that the local horizon
  /// cannot see past (clusters of trunks, concave obstacles).
  double progress_timeout = 6.0;
  /// After k failed replans in a row the budget is planner.time_budget_ms x
  /// min(2^k, this) (>= 1; 1 = fixed budget): a braking or hovering drone
  /// can afford a longer search (16 ms at the defaults, far inside a flight
  /// controller's 500 ms offboard timeout).
  double plan_budget_growth_max = 8.0;
  /// CPU-time budget of one detour search (progress_timeout) [ms], > 0.
  double detour_budget_ms = 20.0;
  /// A drone that made no progress for progress_timeout while it followed
  /// a detour failed to pass where the detour leads: the next detour
  /// searches keep out of a vertical column of this radius [m] (>= 0; 0 =
  /// off; every height: over or under the same gap rarely helps, and a
  /// ball is simply passed above or below) round the detour about a metre
  /// ahead of the drone, for detour_avoid_lifetime
  /// [s] (> 0), so the drone tries another way instead of the same gap
  /// again. When no way is left the balls are forgotten.
  double detour_avoid_radius = 0.5;
  double detour_avoid_lifetime = 40.0;
  DroneId core_planner = 0;           ///< the drone that plans the initial core

  // Delivery over a lossy, delayed link (docs/integration.md, "Delivery").
  /// A drone re-sends its trajectory when it has sent none for this long,
  /// and the issuer of the core it holds re-sends that core this often
  /// [s], > 0. A drone waiting for its core announces itself (a hold
  /// trajectory) at half this period.
  double rebroadcast_period = 0.5;
  /// A drone seen on an older core gets this drone's core (addressed) at
  /// most this often [s], > 0.
  double core_relay_period = 0.5;
  /// A drone without a core this long after its first step [s], > 0, plans
  /// one itself (plus 0.25 s per id after core_planner, so that one drone
  /// goes first); covers a lost core planner.
  double core_wait_timeout = 3.0;
  /// A neighbour trajectory not confirmed (sent or re-sent) for longer than
  /// this [s], > 0, is stale: its clearance grows by stale_growth [m/s]
  /// beyond this age, up to stale_margin_max [m].
  double neighbour_stale_age = 0.8;
  double stale_growth = 1.0;
  double stale_margin_max = 1.0;
  /// A neighbour not heard for this long [s] (> neighbour_stale_age) is
  /// lost: left out of the swarm's progress and of the boundary search
  /// until it is heard again (counted, logged). kVirtualCore: it is then
  /// avoided on its slot of the current core (a drone whose radio failed
  /// flies on toward its slot), with lost_margin [m] of extra clearance;
  /// the baselines leave it out of avoidance too.
  double neighbour_lost_age = 4.0;
  double lost_margin = 0.5;
  /// Sightings (Agent::on_sighting): a neighbour whose trajectory is stale
  /// or lost (or never heard) and that this drone saw within
  /// sighting_max_age [s] (> 0) is avoided on a straight line from where it
  /// was seen, at the velocity seen, over sighting_horizon [s] (> 0), with
  /// sighting_margin [m] (>= 0) of extra clearance: what a drone's own
  /// sensors say beats an old radio message or a guess on the core.
  double sighting_max_age = 0.5;
  double sighting_horizon = 2.0;
  double sighting_margin = 0.3;
  /// The module configs as the agent runs them: planner with max_vel /
  /// max_acc from the drone's limits (and no further topologies without
  /// Additions::topologies), core with max_acc, allocation with the paper's
  /// sigma rule without Additions::close_gap_sigma.
  opt::PlannerConfig effective_planner() const;
  formation::CoreConfig effective_core() const;
  formation::SpeedAllocationConfig effective_allocation() const;
  /// Throws ConfigError naming the field (AgentConfig.X, or
  /// AgentConfig.planner.X for a field of a module config).
  void validate() const;
};

enum class AgentStatus : std::uint8_t {
  kIdle = 0,          ///< nothing to do this step
  kWaitingForCore,    ///< kVirtualCore: no core trajectory yet
  kPlanned,           ///< a new trajectory was produced
  kApproximate,       ///< a new, usable but not fully safe-checked trajectory
  kPlanFailed,        ///< replanning failed; the previous trajectory is kept
  kEmergencyStop,     ///< no safe trajectory: stopping
  kArrived,           ///< at the final goal
};
const char* to_string(AgentStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, AgentStatus s);

/// Compute time of one step's parts [ms]: CPU time of the calling thread
/// (POSIX CLOCK_THREAD_CPUTIME_ID; a steady clock elsewhere), so a step
/// preempted on a loaded computer is not charged for the others' work
/// (total_ms and the *_wall_ms fields: the steady clock).
struct StepTimings {
  double plan_ms = 0;        ///< local replan (front end + optimization), 0 when none
  double core_ms = 0;        ///< core (re-)planning
  double detection_ms = 0;   ///< large-obstacle detection (Alg. 1)
  /// Large-obstacle work on the critical path of a solution: detection that
  /// declared an obstacle, the local boundary search, the core re-plan and
  /// the ALAS guide point (section III).
  double search_ms = 0;
  /// The ALAS guide-point part of search_ms (every drone computes its own,
  /// in parallel with the others).
  double alas_ms = 0;
  /// Detour search of a drone that stopped getting closer to its goal (a
  /// coarse A* to the final goal on its own map), 0 when none ran.
  double detour_ms = 0;
  /// The whole step() on the steady (wall) clock, whatever ran in it: what
  /// a control loop's deadline sees (includes preemption).
  double total_ms = 0;
  /// Wall-clock time of the same parts as search_ms, alas_ms and plan_ms
  /// (steady clock: includes the time the thread was preempted; the
  /// simulator's solution_wall_ms).
  double search_wall_ms = 0;
  double alas_wall_ms = 0;
  double plan_wall_ms = 0;
};

struct StepResult {
  AgentStatus status = AgentStatus::kIdle;
  std::optional<spline::UniformBSpline> trajectory;  ///< new trajectory to execute, if any
  std::vector<comm::Message> outbox;                 ///< to publish
  StepTimings timings;
  bool replanned = false;        ///< a local replan ran this step (timings.plan_ms valid)
  bool core_replanned = false;   ///< this drone re-planned the core
  bool large_obstacle_declared = false;  ///< this drone initiated a boundary search
  /// This step's replan is the first one on a core version (the end of a
  /// large-obstacle solution for this drone when it follows a core re-plan).
  bool replanned_on_new_core = false;
  std::string detail;            ///< why (for logs)
};

/// Counters an integrator can watch.
struct AgentStats {
  std::uint64_t replans = 0, plan_failures = 0, emergency_stops = 0;
  std::uint64_t messages_accepted = 0, messages_refused = 0;
  std::uint64_t core_updates = 0, core_updates_refused = 0, core_replans = 0;
  std::uint64_t speed_allocations = 0;
  std::uint64_t large_obstacles = 0;
  std::uint64_t detours = 0;        ///< detour paths adopted (after progress stalled or plans failed)
  std::uint64_t failure_detours = 0;  ///< of which after AgentPolicy::detour_after_failures failed plans
  std::uint64_t detour_avoids = 0;  ///< places later detours avoid (no progress on a detour there)
  std::uint64_t trail_detours = 0;  ///< detours that pass a cell of a neighbour's trail (Additions::trails)
  std::uint64_t fine_detours = 0;   ///< detours only the search at the map's resolution found (a pocket)
  std::uint64_t escapes = 0;        ///< escape-point plans of a hovering drone
  std::uint64_t edge_exits = 0;     ///< plans of a hovering drone across the inflation's edge it was caught on (opt::PlanRequest::leave_edge)
  std::uint64_t unseen_stops = 0;   ///< stops after a failed plan: the kept trajectory ran into unseen space within the stopping distance
  std::uint64_t unseen_replans = 0; ///< replans requested because the trajectory's stopping stretch reached unseen space
  std::uint64_t creeps = 0;         ///< plans flown as a slow creep along the A* path (opt::PlannerConfig::Creep)
  std::uint64_t varied_retries = 0;    ///< retries planned with a changed problem (Additions::varied_retries)
  std::uint64_t grown_budgets = 0;     ///< replans with a budget grown after failures (Additions::budget_growth)
  std::uint64_t budget_cuts = 0;       ///< replans the time budget ended (opt::PlanResult::budget_exhausted)
  std::uint64_t other_topologies = 0;  ///< plans whose result came from a further initial guess (Additions::topologies)
  std::uint64_t guides = 0;            ///< ALAS guide points set (section III-D)
  // Our additions to the paper's method (docs/architecture.md, "The agent's
  // step"): how often each one fired.
  std::uint64_t core_term_dropped = 0;         ///< plans without J_v after two failed plans in a row (or on a detour)
  std::uint64_t core_term_dropped_limits = 0;  ///< second plans without J_v because the first exceeded the limits
  std::uint64_t core_path_guides = 0;          ///< plans guided along the core's path after failed plans
  std::uint64_t conflict_stops = 0;            ///< stops because the kept trajectory came too close to a neighbour
  std::uint64_t unresolved_searches = 0;       ///< searches nobody resolved: core through the farthest endpoint, slowed
  std::uint64_t core_speed_restores = 0;       ///< slowed cores re-planned at full speed past the obstacle
  std::uint64_t core_roundings = 0;            ///< core re-plans with the rounding points beside g_c
  std::uint64_t lost_link_layers = 0;          ///< times this drone, hearing nobody, took the separation layer
  std::uint64_t quiet_paths = 0;               ///< times a quiet neighbour's path was laid out to avoid (Additions::quiet_paths)
  std::uint64_t layer_ceilings = 0;            ///< plans kept off a quiet neighbour's separation layer (Additions::lost_link_layer)
  std::uint64_t layer_holds = 0;               ///< plans of a drone hearing nobody held on its own layer (Additions::lost_link_layer)
  // Delivery (docs/integration.md, "Delivery").
  std::uint64_t messages_stale = 0;      ///< refused as older than held (part of messages_refused)
  std::uint64_t trajectory_resends = 0;  ///< own trajectory re-sent unchanged (or hold announcements)
  std::uint64_t core_resends = 0;        ///< core re-broadcast by its issuer
  std::uint64_t core_relays = 0;         ///< core sent to one drone found on an older core
  std::uint64_t core_timeouts = 0;       ///< a core planned by this drone after waiting core_wait_timeout
  std::uint64_t neighbours_stale = 0;    ///< times a neighbour became stale
  std::uint64_t neighbours_lost = 0;     ///< times a neighbour was declared lost
  std::uint64_t stamps_ahead = 0;        ///< trajectories stamped > 0.2 s in this drone's future (clock skew)
  std::uint64_t sightings = 0;           ///< sightings accepted (Agent::on_sighting)
  std::uint64_t sightings_refused = 0;   ///< sightings refused (bad id or field, from the future, older than held)
  std::uint64_t sighted_tracks = 0;      ///< times a neighbour came to be avoided on its sighting
};

/// One AgentStats counter by the name results.json and the vcore-node report
/// give it.
struct AgentStatsCounter {
  const char* name;
  std::uint64_t AgentStats::*field;
};

/// The AgentStats counters a run reports per trial (results.json "counters",
/// after the link's and the messages' own), in that order: delivery, then
/// our additions to the paper's method. One list, so the in-process
/// simulator and the DDS nodes report the same names.
inline const std::vector<AgentStatsCounter>& reported_agent_counters() {
  static const std::vector<AgentStatsCounter> kList = {
      {"trajectory_resends", &AgentStats::trajectory_resends},
      {"core_resends", &AgentStats::core_resends},
      {"core_relays", &AgentStats::core_relays},
      {"core_timeouts", &AgentStats::core_timeouts},
      {"neighbours_stale", &AgentStats::neighbours_stale},
      {"neighbours_lost", &AgentStats::neighbours_lost},
      {"stamps_ahead", &AgentStats::stamps_ahead},
      {"sightings", &AgentStats::sightings},
      {"sighted_tracks", &AgentStats::sighted_tracks},
      {"detours", &AgentStats::detours},
      {"failure_detours", &AgentStats::failure_detours},
      {"detour_avoids", &AgentStats::detour_avoids},
      {"trail_detours", &AgentStats::trail_detours},
      {"fine_detours", &AgentStats::fine_detours},
      {"escapes", &AgentStats::escapes},
      {"edge_exits", &AgentStats::edge_exits},
      {"unseen_stops", &AgentStats::unseen_stops},
      {"unseen_replans", &AgentStats::unseen_replans},
      {"creeps", &AgentStats::creeps},
      {"varied_retries", &AgentStats::varied_retries},
      {"grown_budgets", &AgentStats::grown_budgets},
      {"budget_cuts", &AgentStats::budget_cuts},
      {"other_topologies", &AgentStats::other_topologies},
      {"guides", &AgentStats::guides},
      {"emergency_stops", &AgentStats::emergency_stops},
      {"core_term_dropped", &AgentStats::core_term_dropped},
      {"core_term_dropped_limits", &AgentStats::core_term_dropped_limits},
      {"core_path_guides", &AgentStats::core_path_guides},
      {"conflict_stops", &AgentStats::conflict_stops},
      {"unresolved_searches", &AgentStats::unresolved_searches},
      {"core_speed_restores", &AgentStats::core_speed_restores},
      {"core_roundings", &AgentStats::core_roundings},
      {"lost_link_layers", &AgentStats::lost_link_layers},
      {"quiet_paths", &AgentStats::quiet_paths},
      {"layer_ceilings", &AgentStats::layer_ceilings},
      {"layer_holds", &AgentStats::layer_holds},
  };
  return kList;
}

/// Another drone seen by this drone's own sensors (a detector on its depth
/// image, a tracker, ...) rather than heard on the radio: where it was and
/// its velocity at `stamp`, on this drone's clock [m, m/s, s].
struct Sighting {
  DroneId id = -1;
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double stamp = 0.0;
};

class Agent {
 public:
  /// @param map this drone's map (must outlive the agent; the shell updates it).
  /// @throws ConfigError for an invalid config or id.
  Agent(const AgentConfig& config, DroneId id, const map::OccupancyMap& map);
  ~Agent();
  Agent(Agent&&) noexcept;
  Agent& operator=(Agent&&) noexcept;

  /// Hand over a message from the transport (validated; refused ones are
  /// counted, never applied). Never throws.
  void on_message(const comm::Message& msg, double now);
  /// The drone's measured state at `now`. Never throws.
  void on_odometry(const State& state, double now);
  /// Hand over a sighting of another drone (AgentConfig::sighting_max_age).
  /// Refused (counted, never applied): an id out of range or this drone's,
  /// non-finite fields, a stamp more than 0.2 s after `now`, or one not
  /// newer than the sighting held. Never throws.
  void on_sighting(const Sighting& sighting, double now);
  /// Plan / replan when due. Never throws.
  StepResult step(double now);

  DroneId id() const noexcept;
  const AgentStats& stats() const noexcept;
  /// Received messages by kind and outcome (accepted, or refused and why,
  /// including Rejection::kStale).
  const comm::MessageStats& message_stats() const noexcept;
  /// The trajectory being executed (empty before the first plan).
  const std::optional<spline::UniformBSpline>& trajectory() const noexcept;
  /// The virtual core currently used (null before it arrives / for baselines).
  const spline::UniformBSpline* core() const noexcept;
  std::uint32_t core_version() const noexcept;
  /// Issuer of the core held (-1 before the first); with core_version() the
  /// core's key (formation::CoreTrack).
  DroneId core_issuer() const noexcept;
  /// The current maximum speed after allocation [m/s].
  double allocated_speed() const noexcept;
  /// The ALAS guide point g_i this drone flies to after a boundary search
  /// (eq. 14), while it holds one [m].
  const std::optional<Vec3>& guide_point() const noexcept;
  /// Where the drones this agent avoids are at shared time t, as it believes
  /// as of its last step: (id, position, extra margin [m]) per neighbour, a
  /// lost one on its predicted slot (for monitors and tests).
  struct Avoided {
    DroneId id;
    Vec3 position;
    double margin;
  };
  std::vector<Avoided> avoided(double t) const;
  bool arrived() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vcore::agent
