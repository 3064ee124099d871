#pragma once
/// @file impl.hpp
/// Agent::Impl (private to src/agent): one drone's agent state and its
/// parts, one file per part of the method:
///   agent.cpp              construction, the step (in which order the parts run)
///   delivery.cpp           messages, neighbours, re-sends and relays (docs/integration.md, "Delivery")
///   formation_keeping.cpp  section II: local goal, speed allocation (eq. 9-10), the local replan with J_v
///   large_obstacles.cpp    section III: detection (Alg. 1), the boundary search state machine,
///                          core re-plans, ALAS guide points (eq. 11-14)
///   fallbacks.cpp          ours: stops, escapes, progress detours
/// Conversions between the modules' result types: vcore/agent/conversions.hpp.
#include "vcore/agent/agent.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

#include "vcore/comm/validate.hpp"
#include "vcore/core/cpu_budget.hpp"
#include "vcore/core/error.hpp"
#include "vcore/core/log.hpp"
#include "vcore/formation/core_penalty.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/core_track.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/formation/laplacian_cost.hpp"
#include "vcore/formation/speed_allocation.hpp"
#include "vcore/assign/alas.hpp"
#include "vcore/obstacle/detector.hpp"
#include "vcore/opt/local_planner.hpp"
#include "vcore/search/boundary_search.hpp"
#include "vcore/spline/fit.hpp"

#include "vcore/agent/conversions.hpp"

namespace vcore::agent {

struct Agent::Impl {
  // Compute timings (StepTimings) are CPU time of the calling thread where
  // POSIX offers it: on a shared or loaded computer a preempted step would
  // otherwise count the other processes' time as ours.
  static double now_ms() { return thread_cpu_ms(); }

  AgentConfig cfg;
  DroneId id;
  const map::OccupancyMap* map;
  formation::FormationTemplate tmpl;
  opt::LocalPlanner planner;
  formation::CorePenalty core_penalty;
  std::optional<formation::LaplacianFormationCost> laplacian;
  /// Soft ceiling (or floor) off a quiet neighbour's separation layer (Additions::lost_link_layer).
  opt::AltitudeCost layer_bound;
  formation::SpeedAllocationConfig alloc_cfg;
  formation::CoreConfig core_cfg;
  comm::ValidationLimits limits;
  comm::MessageStats msg_stats;

  std::optional<spline::UniformBSpline> traj;
  /// A trajectory adopted from an edge exit (opt::PlanResult::left_edge)
  /// crosses the inflated band on its way out until this time: the agent's
  /// own checks of it (safety_check, the kept trajectory after a failed
  /// plan) skip the inflated cells before it, not the sensed ones.
  /// -infinity for any other trajectory.
  double edge_leave_until = -std::numeric_limits<double>::infinity();
  /// Whether `traj` meets the map's obstacles in [t0, t1] (0.05 s steps),
  /// with the edge exit's allowance.
  bool traj_collides(double t0, double t1) const;
  formation::CoreTrack core_track;
  const spline::UniformBSpline* core = nullptr;  // &core_track.core() once there is one
  std::uint32_t seq = 0;

  std::vector<std::optional<spline::UniformBSpline>> others;  // by drone id
  std::vector<opt::Neighbour> neighbours;
  bool neighbours_dirty = true;  // rebuild the whole list (who is in it, how)
  // A neighbour's new trajectory alone changes only its own entry, copied in
  // place: in a large swarm some neighbour's trajectory arrives nearly every
  // step, and copying all N - 1 each time was a tenth of the CPU at N = 64.
  std::vector<int> neighbour_slot;       // by drone id: index of its trajectory entry, -1 none
  std::vector<char> trajectory_changed;  // by drone id: others[j] replaced since the last rebuild
  bool any_trajectory_changed = false;

  // Delivery (docs/integration.md, "Delivery"): what this drone knows of
  // each neighbour's messages, and what it re-sends.
  struct Peer {
    std::uint32_t seq = 0;        // sequence of the trajectory held
    double stamp = -std::numeric_limits<double>::infinity();  // its latest confirmation
    std::uint32_t core_version = 0;  // the core it flies on (issuer -1: none)
    DroneId core_issuer = -1;
    double last_relay = -std::numeric_limits<double>::infinity();
    double margin = 0.0;          // stale allowance [m]
    bool stale = false, lost = false;
    bool quiet = false;           // avoided along its path (Additions::quiet_paths)
    std::optional<Sighting> seen;  // the latest sighting (Agent::on_sighting)
    bool on_sighting = false;      // avoided on it now
  };
  std::vector<Peer> heard;
  bool hears_nobody = false;  // no other drone heard for AgentPolicy::lost_link_age: Additions::lost_link_layer
  bool on_layer = false;      // the last plan went to the separation layer (Additions::quiet_paths)
  std::vector<opt::Neighbour> layer_neighbours;  // ... and whom it avoided there: last trajectories, no allowance
  std::vector<DroneId> relay_to;  // drones to send our core to this step
  double last_traj_sent = -std::numeric_limits<double>::infinity();
  double last_core_sent = -std::numeric_limits<double>::infinity();
  double core_since = 0.0;        // when the core held was applied
  double first_step = std::numeric_limits<double>::quiet_NaN();
  std::optional<spline::UniformBSpline> hold;  // announced while waiting for a core
  std::optional<comm::BoundaryResolvedMsg> last_resolution;  // ours, re-sent with our core
  struct PastCore {
    std::uint32_t version;
    DroneId issuer;
    spline::UniformBSpline core;
  };
  std::vector<PastCore> past_cores;  // the last 4 replaced cores
  struct SlowedCore {
    std::uint32_t version;  // the slowed core (issued by this drone)
    Vec3 collision_point;   // of the unresolved search
    Vec3 endpoint;          // the farthest endpoint known (moves on as the map grows)
    Vec3 direction;         // away from the collision point along the obstacle (unit)
    double next_check;
  };
  std::optional<SlowedCore> slowed;  // restore_core_speed

  State odom;
  bool have_odom = false;
  double last_replan = -std::numeric_limits<double>::infinity();
  double last_check = -std::numeric_limits<double>::infinity();
  double last_alloc = -std::numeric_limits<double>::infinity();
  double first_plan_time = std::numeric_limits<double>::quiet_NaN();
  double v_alloc;
  bool replan_requested = true;
  std::string replan_reason = "first plan";
  bool arrived = false;
  AgentStats stats;

  // Section III: large obstacles.
  obstacle::LargeObstacleDetector detector;
  search::BoundarySearch fsm;
  double last_detect = -std::numeric_limits<double>::infinity();
  double search_cooldown_until = -std::numeric_limits<double>::infinity();
  std::optional<search::SearchAction> pending_resolution;  // waits for its core version
  std::optional<Vec3> guide;     // g_i (eq. 14)
  Vec3 guide_direction = Vec3::UnitX();
  double guide_until = 0.0;
  // Core (version, issuer) of the last replan: two drones may publish the
  // same version (both ends of a wall resolved at once); the issuer tells them apart.
  std::uint32_t planned_core_version = 0;
  DroneId planned_core_issuer = -1;
  int consecutive_failures = 0;  // plan failures in a row (retry back-off)
  // Progress toward the goal and the detour that restores it.
  double best_goal_dist = std::numeric_limits<double>::infinity();
  double best_goal_time = 0.0;
  double best_detour_remaining = std::numeric_limits<double>::infinity();  // along the detour held
  /// Length left along the detour from its point nearest to p (plus the way there).
  double detour_remaining(const Vec3& p) const;
  double last_failure_detour = -std::numeric_limits<double>::infinity();  // AgentPolicy::detour_after_failures
  opt::AStar detour_astar{detour_astar_config(6.0, cfg.policy.detour_clearance)};
  // The same search over the whole map, when the box around the drone and
  // its goal holds no way (a forest's pocket can open only far to the side).
  opt::AStar detour_astar_wide{detour_astar_config(1e4, cfg.policy.detour_clearance)};
  // And without the clearance: the drone may have come in through a gap
  // the clearance closes (seen better once passed).
  opt::AStar detour_astar_narrow{detour_astar_config(1e4, 0.0)};
  // And at the map's own resolution, in a box round the drone and its goal:
  // a pocket the drone came into through a passage narrower than two
  // coarse cells is closed on the coarse lattice (docs/experiments.md,
  // "Pockets the coarse detour cannot leave").
  opt::AStar detour_astar_fine{detour_astar_fine_config(map->resolution())};
  // Where fresh neighbours have flown (Additions::trails), in cells of the
  // detour lattice (every detour search reads them), and each one's last
  // trail point.
  opt::FreeHints trails{0.2};
  std::vector<std::optional<Vec3>> trail_last;
  double last_trail_sample = -std::numeric_limits<double>::infinity();
  void record_trails(double now);
  Vec3List detour;              // thinned path to the final goal
  std::vector<bool> detour_chord_free;  // chord k -> k+1 was free when searched
  double detour_until = -std::numeric_limits<double>::infinity();
  double last_detour_check = -std::numeric_limits<double>::infinity();
  // Where detours led the drone without progress (AgentConfig::detour_avoid_radius).
  std::vector<opt::AStar::Avoid> detour_avoid;
  std::vector<double> detour_avoid_until;

  static opt::AStarConfig detour_astar_config(double margin, double clearance);
  static opt::AStarConfig detour_astar_fine_config(double resolution);

  Impl(const AgentConfig& c, DroneId i, const map::OccupancyMap& m);

  static search::BoundarySearchConfig make_search_config(const AgentPolicy& p, double radius);

  const Vec3& goal() const { return cfg.goals[id]; }

  /// A sighting held is used for neighbour j now: fresh, and the radio
  /// gives nothing better (no trajectory, or a stale or lost one).
  bool use_sighting(int j, double now) const {
    const Peer& p = heard[j];
    return p.seen && now - p.seen->stamp <= cfg.sighting_max_age && (!others[j] || p.stale || p.lost);
  }

  /// Straight line from the sighting at its velocity over sighting_horizon
  /// (a uniform cubic reproduces a line with control points on it).
  spline::UniformBSpline sighting_line(const Sighting& si) const;

  void on_sighting(const Sighting& si, double now);

  void rebuild_neighbours();

  /// Ages of the neighbours' trajectories: stale ones get a growing margin,
  /// lost ones leave the neighbour list (both counted and logged).
  void update_peers(double now);

  /// (version, issuer) order of formation::CoreTrack; issuer -1 = no core.
  static bool core_key_less(std::uint32_t va, DroneId ia, std::uint32_t vb, DroneId ib) {
    if (ia < 0 || ib < 0) return ia < 0 && ib >= 0;
    return va < vb || (va == vb && ia < ib);
  }

  /// A neighbour flying on an older core than ours (or none) gets ours,
  /// addressed, once our own broadcast has had its chance.
  void maybe_relay(DroneId j, double now);

  formation::CoreUpdateStatus apply_core(const spline::UniformBSpline& s, std::uint32_t version, DroneId issuer,
                                         double now);

  // Search messages are handled in step() (they may trigger map work).
  std::vector<comm::Message> inbox_search;

  bool large_obstacles_on() const {
    return cfg.mode == FormationMode::kVirtualCore && cfg.large_obstacle_handling;
  }

  void refuse(const comm::Message& msg, comm::Rejection r);

  void on_message(const comm::Message& msg, double now);

  /// Start state of a replan: on the current trajectory when we fly it
  /// (smooth hand-over, as [14]), the odometry otherwise.
  State start_state(double now) const;

  /// Local goal: kVirtualCore flies to its formation slot on the core
  /// trajectory one horizon ahead; baselines fly the straight line to their own goal.
  void local_goal(const State& s, double now, Vec3& g, Vec3& gv, Vec3List& via, double horizon) const;

  /// A trajectory to rest from the current state (emergency): along the
  /// current trajectory's path when that stops short of anything the map
  /// shows (the path curves round what the planner saw), a straight brake
  /// otherwise; of two that both run into something, the later collision.
  std::optional<spline::UniformBSpline> stop_trajectory(const State& s, double now) const;

  /// Escape point for a drone whose plans keep failing while it hovers: a
  /// point 0.5-3 m away in known free space, reachable along a free straight
  /// line that comes no closer to a neighbour (where it is at `now`) than
  /// AgentConfig::conflict_distance unless the drone is already closer,
  /// ranked by its distance to the goal; `attempt` picks a further one
  /// down the ranking each time, so no two retries ask the same question.
  std::optional<Vec3> escape_point(const State& s, int attempt, double now) const;

  /// The initial core (eq. 1-2) from the template. The core planner
  /// publishes version 1; a drone that plans it after core_wait_timeout
  /// publishes version 0, so the core planner's, when it is heard, wins.
  void plan_initial_core(double now, StepResult& r, std::uint32_t version);

  void maybe_allocate_speed(double now);

  void safety_check(double now);

  /// Does the current trajectory come too close to a neighbour's soon?
  bool drone_conflict(double now);
  /// The kept trajectory's stretch the drone could no longer stop short of
  /// lies in seen space: the planner's rule for a new plan
  /// (opt::PlannerConfig::seen_stopping_prefix) applied to the old one.
  bool kept_stretch_seen(double now) const;
  /// The altitudes plans keep: opt::altitude_band moved in by the planner's
  /// soft altitude_margin (may cross when the band is thinner than that).
  void kept_band(double& z_lo, double& z_hi) const;
  /// The separation layer of a drone whose goal is at goal_z
  /// (Additions::lost_link_layer): goal_z + lost_link_altitude_offset when
  /// the kept band leaves room above, else below, else NaN (no layer).
  double layer_altitude(double goal_z) const;
  /// Neighbour j's separation layer, from its slot's goal on the current
  /// core; NaN without a layer, a core, or Additions::lost_link_layer.
  double neighbour_layer(int j) const;
  /// Additions::quiet_paths: neighbour j avoided along its last trajectory.
  void add_quiet_path(int j);

  // ---------------------------------------------------------------- section III
  search::PeerPositions peer_positions(double now) const;

  /// The core time in [start, t_hi] (sampled every `step` down from t_hi)
  /// whose position is nearest to p.
  double nearest_core_time(const Vec3& p, double t_hi, double step) const;

  /// The swarm's progress on the core: the core time in [start, now] whose
  /// position is nearest to the swarm's centroid (own odometry + the others'
  /// broadcast trajectories). Equals `now` while the swarm keeps up; earlier
  /// when it is held back (e.g. behind a wall the core passed through).
  double swarm_core_time(double now) const;

  /// The horizontal direction of travel past an obstacle end: toward the
  /// core's goal, perpendicular to v_d = g_c - collision point (unit; zero
  /// when the goal lies along v_d).
  Vec3 travel_past(const Vec3& g_c, const Vec3& collision_point) const;

  /// Re-plan the core from the swarm's progress point through g_c to its goal
  /// (section III-C); `speed_factor` < 1 slows the swarm (unresolved case).
  bool replan_core_through(const Vec3& g_c, const Vec3& collision_point, double now, double speed_factor,
                           StepResult& r);

  /// A gap is only a gap when this drone's map has the way through it free:
  /// the segment from p_b on to g_c = p_b + R v_d (section III-C) must not
  /// cross an occupied cell (a partly seen wall can look open at p_b).
  bool detour_free(const Vec3& collision_point, const Vec3& p_b) const;

  /// ALAS guide point g_i around g_c (eq. 11-14) on the current core.
  void set_guide(const Vec3& g_c, double now, StepResult& r);

  void log_event(double now, const std::string& what) const;

  static std::string fmt(const Vec3& v);

  /// The boundary search state machine driven by one plain loop: apply an
  /// output (its activations, broadcast and action), execute the action,
  /// feed its result back, which gives the next output.
  void process(search::SearchOutput out, double now, const State& s, StepResult& r);
  /// One output: messages to the outbox, the action run; the state
  /// machine's answer to the action's result when `feed` (none when the
  /// action has no result to give back).
  std::optional<search::SearchOutput> execute(const search::SearchOutput& out, double now, const State& s,
                                              StepResult& r, bool feed);

  /// restore_core_speed: after an unresolved search the paper's drones
  /// "continuously search for guide points using the updated map"
  /// (section III-B, last paragraph). The drone that slowed the core looks
  /// for the obstacle's end again every policy.detection_period while no search runs:
  /// the local step of the boundary search at the farthest endpoint, which
  /// follows the obstacle on the grown map (the endpoint moves on with it).
  /// Once free neighbours show the end, the core is re-planned at full
  /// speed through the real guide point g_c = p_b + R v_d, as a resolved
  /// search would have done. (An earlier attempt re-planned straight to the
  /// goal once the swarm reached g_c: it cut the corner of E5's wall and
  /// lost a third of its trials.)
  void restore_core_speed(double now, StepResult& r);

  void handle_large_obstacles(double now, const State& s, StepResult& r);

  StepResult step(double now);

  /// A rest trajectory at p from t0 (what a drone waiting for its core announces).
  static spline::UniformBSpline rest_at(const Vec3& p, double t0);

  /// Stamp what this step sends, and add the re-sends of the delivery
  /// protocol (docs/integration.md, "Delivery").
  void announce(double now, StepResult& r);

  StepResult step_planning(double now);

  /// The straight segment a -> b is free on the (inflated) map, sampled
  /// every half cell; unknown space counts as free, as for the detour search.
  bool chord_free(const Vec3& a, const Vec3& b) const;

  /// Index of the detour point nearest to p (detour not empty).
  std::size_t nearest_detour_point(const Vec3& p) const;

  /// A drone that has not come 0.5 m closer to its goal for
  /// progress_timeout searches a detour to the goal on its own map and
  /// follows it (for 2 progress timeouts, or until it makes progress again).
  void track_progress(double now, const State& s, StepResult& r);

  /// Searches the detour to the goal on this drone's map (coarse A*, the
  /// box first, then the whole map, then without the clearance) and adopts
  /// it, and asks for a replan; false when there is none.
  bool search_detour(double now, const State& s, StepResult& r);

  /// The drone followed a detour and made no progress: keep the next
  /// detour searches out of the passage it could not pass, a column of
  /// detour_avoid_radius round the detour about a metre ahead (never over
  /// the drone itself or its goal).
  void avoid_stuck_passage(double now, const Vec3& p);

  /// Retry after 0.1 s, doubling with every further failure up to the
  /// replan period (a drone stuck in a dead end must not burn the CPU).
  double retry_delay() const {
    return std::min(cfg.replan_period, cfg.policy.retry_backoff * std::pow(2.0, std::max(0, consecutive_failures - 1)));
  }

  void replan(double now, const State& s, StepResult& r);
};

}  // namespace vcore::agent
