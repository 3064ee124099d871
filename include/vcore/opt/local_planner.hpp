#pragma once
/// @file local_planner.hpp
/// The EGO-Swarm style local planner of one drone (paper eq. 6, following
/// [14]): initial guess (a least-squares fit), A* front end for the {p, v}
/// anchors, L-BFGS optimization, rebound, weight raises, time
/// re-allocation and a final check against the map.
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "vcore/core/paper.hpp"
#include "vcore/map/occupancy_map.hpp"
#include "vcore/opt/astar.hpp"
#include "vcore/opt/cost_terms.hpp"
#include "vcore/opt/optimizer.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::opt {

/// What a planning budget counts (PlannerConfig::budget_clock).
enum class BudgetClock { kCpuTime, kWork };
const char* to_string(BudgetClock c) noexcept;

struct PlannerConfig {
  double lambda_s = paper::kLambdaSmooth;      ///< smoothness weight lambda_s (eq. 6; paper 1.0)
  double lambda_d = paper::kLambdaFeasibility;      ///< feasibility weight lambda_d (eq. 6; paper 0.1)
  double lambda_c = paper::kLambdaCollision;      ///< obstacle weight lambda_c (eq. 6; paper 0.5)
  double lambda_w = paper::kLambdaSwarm;      ///< reciprocal weight lambda_w (eq. 6; paper 0.5)
  double lambda_terminal = 10.0; ///< weight of the terminal term toward the local goal, > 0
  double max_vel = 2.0;          ///< v_max per axis [m/s], > 0
  double max_acc = 3.0;          ///< a_max per axis [m/s^2], > 0
  double max_jerk = std::numeric_limits<double>::infinity();  ///< j_max per axis [m/s^3], > 0 (inf = off, as EGO-Swarm)
  /// d_cp [m], > 0; knot span dt = 1.5 d_cp / v_max (section II-C).
  /// EGO-Swarm uses 0.4; 0.2 measured better in dense clutter, where
  /// 0.6 m between control points at cruise cannot bend through gaps the
  /// inflated map keeps 0.2-0.5 m wide (dense forest at 1.0 m/s with the
  /// detours after failed plans: 25 -> 70 % success, failed replans per
  /// trial 525 -> 156; docs/experiments.md,
  /// "Detours after failed plans and finer control points").
  double control_point_spacing = 0.2;
  double obstacle_clearance = 0.5;     ///< s_f of J_c [m], > 0
  double swarm_clearance = 1.0;        ///< C of J_w, centre to centre [m], > 0
  double swarm_z_scale = 2.0;          ///< ellipsoid ratio of J_w, > 0
  double swarm_check_fraction = 2.0 / 3.0;  ///< part of the trajectory J_w checks, in (0, 1]
  double planning_horizon = 7.5;       ///< local goals farther than this are pulled in [m], > 0
  int max_rebounds = 20;               ///< rebound restarts per plan, >= 0
  int max_weight_raises = 3;           ///< lambda_c raises after a failed final check, >= 0
  /// lambda_c is multiplied by this at each raise, > 1 (EGO-Planner's
  /// rebound raises its collision weight the same way; 2 chosen by hand).
  double weight_raise_factor = 2.0;
  int max_time_reallocations = 2;      ///< knot-span stretches per plan, >= 0
  /// lambda_d is multiplied by this at each time re-allocation, >= 1: the
  /// soft limit lost against the other terms once, so the stretched curve
  /// weighs it more (chosen by hand; 1 keeps the paper's lambda_d).
  double reallocation_feasibility_factor = 4.0;
  /// Re-allocate when a control-point limit is exceeded by more than this
  /// relative amount (the convex hull bounds the curve), >= 0.
  double reallocation_tolerance = 0.02;
  /// A result over its limits by at most this factor is still usable
  /// (kApproximate: the tracking controller absorbs 5 %), beyond it a
  /// failure; >= 1.
  double approximate_limit_ratio = 1.05;
  /// The final check samples the curve as if it flew this many times
  /// v_max, >= 1: a curve a little over its limits still skips no cell.
  double check_speed_factor = 1.8;
  /// The stretch of a plan the drone could no longer stop short of must
  /// lie in space the map has seen: from the start (beyond the start's
  /// own inflation radius) for seen_prefix_reaction + v / a_max seconds,
  /// a sample in an unknown cell fails the final check like a collision
  /// (detail "unseen space within the stopping distance"). v is v_max (a
  /// plan may speed up into what it has not seen), or the start's own
  /// speed when that is below seen_prefix_rest_speed: a hovering drone
  /// whose camera looks elsewhere must still be able to start (with v_max
  /// there a drone hovered for 100 s in E3 at 2 m/s). That is one sensing
  /// and check period, then a stop along the path (opt::stop_along needs
  /// 0.825 v^2 / a_max of it at speed v), with a margin. Beyond it unknown
  /// space counts as free (EGO-Swarm's rule everywhere). In the dense
  /// forest a trunk hidden behind another appeared within a stopping
  /// distance when a drone rounded the first (docs/experiments.md,
  /// "Unseen space within the stopping distance"). false: unknown is free
  /// everywhere.
  bool seen_stopping_prefix = true;
  double seen_prefix_reaction = 0.2;    ///< [s], finite, >= 0
  double seen_prefix_rest_speed = 0.5;  ///< [m/s], finite, >= 0
  int degree = 3;                      ///< spline degree p, >= 1 (cubic as [14])
  double check_step = 0.0;             ///< final-check sample spacing [m]; 0 = half the map resolution
  /// Part of the trajectory (from its start) that must be collision-free
  /// for kApproximate when the rest collides, in (0, 1] (EGO-Swarm checks 2/3).
  double safe_fraction = 2.0 / 3.0;
  /// A curve sample in an obstacle marks every interior control point of
  /// its segment (true) or only the one of largest influence (false).
  bool mark_segment_interior = false;
  /// An existing anchor "explains" a colliding control point (no rebound)
  /// only when the point is behind its plane and within this distance of
  /// its surface point [m], > 0.
  double anchor_relevance = 1.0;
  /// When a plan fails with a collision (or no path), retry once with the
  /// initial guess along an A* path from the start to the local goal
  /// (a second topology, in the spirit of [14]'s multiple guesses).
  bool retry_with_astar_guess = true;
  /// CPU time one plan() may spend, over every guess, solve and repair
  /// (thread CPU time where POSIX offers it) [ms], finite and > 0. When it
  /// runs out, plan() returns the best usable result found so far, or
  /// kFailed / kTimeBudget (the caller keeps a safe trajectory or brakes:
  /// braking_trajectory()). Default from the runs in docs/performance.md
  /// ("Choosing the budget"): 2, 3, 8 and 20 ms gave the same success in E3,
  /// E4, E5 and E6; 2 ms bounds the tail (a failing plan retries soon with
  /// another problem instead of repairing one for 20 ms).
  double time_budget_ms = 2.0;
  /// What time_budget_ms counts. kCpuTime (the default, for flight): the
  /// thread's CPU time. kWork: the planner's own count of the work it did
  /// (WorkMeter: cost evaluations by size, A* expansions and cell
  /// readings, final-check samples), calibrated to about 1 ms of CPU per ms of budget on the
  /// reference machine, so that a plan depends on its request alone, not on
  /// the computer's speed or load: what a simulator needs to make a
  /// trial repeatable from its seed (vcore-sim's default). plan() still
  /// reports the CPU time it took (PlanResult::cpu_ms).
  BudgetClock budget_clock = BudgetClock::kCpuTime;
  /// A plan that comes closer than this to a neighbour's broadcast
  /// trajectory (centre to centre, same time, over the swarm_check_fraction
  /// part) is not usable (kDroneConflict; another topology is tried) [m],
  /// finite, >= 0 (0 = off). J_w alone is a soft term.
  double conflict_distance = 0.5;
  /// Altitude limits of the drone's centre [m] (unset: none), finite when
  /// set, min_altitude < max_altitude. The map's z bounds always apply too.
  /// The tighter of the two, moved inward by the map's inflation (floor and
  /// ceiling are surfaces like any obstacle) when the range leaves room,
  /// is a hard limit of every check; AltitudeCost pushes the control points
  /// a further altitude_margin inside it.
  std::optional<double> min_altitude;
  std::optional<double> max_altitude;
  double lambda_altitude = 10.0;  ///< weight of AltitudeCost, finite and >= 0
  double altitude_margin = 0.3;   ///< AltitudeCost starts this far inside the limits [m], finite and >= 0
  /// Topologically distinct initial guesses tried when the first one fails
  /// (past the first blocking obstacle on either side, over and under it).
  struct Topology {
    /// false: no further guess at all (neither detours nor the way out of
    /// the inflation nor the straight line after a guided first guess).
    bool enabled = true;
    int max_detours = 4;               ///< detour guesses per plan, in [0, 8]
    double max_detour_distance = 4.0;  ///< farthest detour point from the blocked point [m], > 0
    double detour_clearance = 0.4;     ///< detour point this far past the first free point [m], >= 0
    bool vertical = true;              ///< also over and under (where the altitude range allows)
  } topology;
  /// Last resort when every optimized guess failed: follow the front
  /// end's A* path to the local goal slowly, with the curve's control
  /// points on the path itself (every A* cell, about 0.1 m apart), no
  /// optimization: a cubic B-spline stays within a few centimetres of a
  /// polyline of such closely spaced points, so a gap the inflated map
  /// keeps open by only a cell or two (a forest's narrow passage, a way out
  /// of the inflation) can be flown where the smooth optimized curve
  /// cannot. The result ends at rest and must pass the same final checks
  /// (map, altitude band, neighbours) as every plan, except the seen
  /// stretch (seen_stopping_prefix: a creep starts from a drone that brakes
  /// or hovers, and stops within centimetres at its speed); PlanResult::crept
  /// says it was used. Cubic splines only (degree 3). The caller should
  /// replan soon after adopting one (the agent: AgentConfig::creep_replan_period).
  /// Off by default: with a time budget of a few ms it cost success in the
  /// dense forest (the slow creep replaces plans a retry with the grown
  /// budget would have found); with a generous budget it gained
  /// (docs/experiments.md, "Creeping through narrow gaps").
  struct Creep {
    bool enabled = false;
    double speed = 0.5;   ///< cruise speed along the path [m/s], > 0 (capped by v_max and a_max at its corners)
    double length = 3.0;  ///< path length followed [m], > 0 (the drone replans long before its end)
    /// Share of the time budget kept for it, in [0, 1): the optimized
    /// guesses stop at (1 - share) x the budget (one A* search and linear
    /// checks fit in the rest; at the 2 ms default 0.4 ms).
    double budget_share = 0.2;
    /// Only for a request with PlanRequest::attempt >= this (>= 0): after
    /// that many failed plans in a row (the drone brakes or hovers); a
    /// drone in flight keeps its optimized plans and their speed. The
    /// budget share is kept back only then.
    int min_attempt = 2;
  } creep;
  AStarConfig astar;                   ///< front-end search
  SolverConfig solver;                 ///< optimizer backend
  /// @throws ConfigError naming the field and value (speeds <= 0, degree < 1, NaN, ...).
  void validate() const;
};

struct PlanRequest {
  double start_time = 0.0;   ///< shared clock [s]
  State start;               ///< position / velocity / acceleration at start_time
  /// Where to go [m]. Farther than planning_horizon: pulled in along the
  /// straight line (end velocity then free); otherwise the end is pulled to
  /// it with `goal_velocity` and zero acceleration.
  Vec3 local_goal = Vec3::Zero();
  Vec3 goal_velocity = Vec3::Zero();  ///< [m/s]
  const map::OccupancyMap* map = nullptr;  ///< required (inflated queries)
  const std::vector<Neighbour>* neighbours = nullptr;  ///< other drones' broadcast trajectories
  /// More terms (not owned), e.g. the virtual-core penalty J_v (eq. 6), a
  /// baseline's formation cost. They see the same SplineView.
  std::vector<WeightedTerm> extra_terms;
  double max_vel = 0.0;      ///< > 0 overrides config.max_vel (dynamic speed allocation, eq. 9) [m/s]
  double knot_span = 0.0;    ///< > 0 overrides 1.5 d_cp / v_max (section II-C dt') [s]
  /// Optional guide points the initial guess passes through in order
  /// (ALAS guide g_i, section III-C) [m].
  Vec3List via_points;
  /// Optional previous trajectory (not owned): when it covers start_time and
  /// no via_points are given, the initial guess follows it (sampled every
  /// knot span) to its end and then goes straight to the goal, as [14] does.
  const spline::UniformBSpline* previous = nullptr;
  /// > 0 overrides PlannerConfig::time_budget_ms for this call [ms] (a
  /// caller that plans twice in one step gives the second the remainder).
  double time_budget_ms = 0.0;
  /// How many times in a row the caller's plans for this situation failed
  /// (>= 0). The planner starts its topologies at a different one for every
  /// attempt, so a retry never repeats the failed problem exactly.
  int attempt = 0;
  /// A start in free space within one map cell of the inflation (a drone
  /// the map closed in around: every way out crosses inflated cells) is
  /// planned as a start inside the inflation: the curve may cross inflated,
  /// not sensed, cells until it is free again, within a second, never
  /// closer to sensed cells than the start (up to the inflation) less half
  /// a cell; the A* front end may leave through the inflated cells within
  /// one inflation and two cells of the start. For
  /// a caller whose plans keep failing at rest (the agent sets it with its
  /// escapes); false: a free start is checked strictly.
  bool leave_edge = false;
};

enum class PlanStatus {
  kSafe,         ///< collision-free on the whole trajectory and within limits
  kApproximate,  ///< usable: free on the first safe_fraction, or a small limit overrun remains
  kFailed,       ///< do not fly it (see PlanFailure)
};
const char* to_string(PlanStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, PlanStatus s);

enum class PlanFailure {
  kNone,
  kInvalidRequest,    ///< NaN, missing map, bad override
  kStartInObstacle,   ///< start position occupied on the raw (not inflated) map
  kGoalOutsideMap,    ///< local goal outside map bounds
  kGoalInObstacle,    ///< local goal occupied and no free point near it
  kNoPath,            ///< the A* front end found no way round
  kOptimizerFailed,   ///< the solver returned kFailed
  kCollision,         ///< the final check found a collision after all restarts
  kLimitsExceeded,    ///< over v_max / a_max after all re-allocations
  kTimeBudget,        ///< PlannerConfig::time_budget_ms ran out before a usable plan
  kDroneConflict,     ///< closer than conflict_distance to a neighbour's trajectory
};
const char* to_string(PlanFailure f) noexcept;
std::ostream& operator<<(std::ostream& os, PlanFailure f);

struct TermCost {
  const char* name = "";  ///< CostTerm::name()
  double weight = 0.0;    ///< lambda used in the last solve
  double cost = 0.0;      ///< unweighted value at the result
};

struct PlanResult {
  PlanStatus status = PlanStatus::kFailed;
  PlanFailure reason = PlanFailure::kNone;  ///< why not kSafe (kNone when safe)
  std::string detail;                       ///< human-readable reason
  spline::UniformBSpline trajectory;        ///< empty on early failures
  std::vector<TermCost> costs;              ///< breakdown per term at the result
  double total_cost = 0.0;                  ///< weighted sum
  Vec3 local_goal = Vec3::Zero();           ///< the goal actually used (after horizon clipping)
  int iterations = 0;                       ///< summed over all solves
  int evaluations = 0;
  int solves = 0;
  bool retried = false;                     ///< the A* guess retry ran (retry_with_astar_guess)
  int rebounds = 0;                         ///< summed over all guesses
  int weight_raises = 0;                    ///< summed over all guesses
  bool time_reallocated = false;
  double knot_span = 0.0;                   ///< of the result [s]
  std::optional<double> collision_time;     ///< first collision found by the final check [s]
  double compute_ms = 0.0;                  ///< wall time of plan() [ms]
  double front_end_ms = 0.0;                ///< of which A* and anchors [ms]
  // ---- topologies and budget ----
  int guesses = 0;       ///< initial guesses optimized (1 = only the first)
  /// Which guess the result comes from: 0 the first (previous trajectory or
  /// straight line), 1.. a detour, -1 the A* path.
  int guess = 0;
  bool budget_exhausted = false;  ///< time_budget_ms ran out during this plan
  /// The start lay inside the inflation or the floor / ceiling margin (not
  /// in a raw obstacle): the trajectory leaves it first; the checks start
  /// where the curve is first free.
  bool started_blocked = false;
  /// A rebound met a colliding run A* found no way round (the solve went on
  /// with the anchors it had).
  bool rebound_without_path = false;
  bool crept = false;     ///< the result follows the A* path slowly (PlannerConfig::Creep)
  bool left_edge = false; ///< planned with PlanRequest::leave_edge from a start on the inflation's edge
  double cpu_ms = 0.0;    ///< thread CPU time of all of plan() [ms] (what a kCpuTime budget counts)
  double work_ms = 0.0;   ///< the work plan() counted [ms of work] (what a kWork budget counts; WorkMeter)
  // ---- where the time went [ms] (steady clock, this thread) ----
  double guess_ms = 0.0;  ///< building initial guesses (polylines, profile, fit, detours)
  double solve_ms = 0.0;  ///< the optimizer
  double check_ms = 0.0;  ///< collision marks, anchors (A*), final checks
};

/// The local planner. Reuses its buffers; never throws in plan() (an
/// invalid request becomes a status). Not thread-safe; one per drone.
class LocalPlanner {
 public:
  /// @throws ConfigError for an invalid config.
  explicit LocalPlanner(const PlannerConfig& config = {});
  ~LocalPlanner();
  LocalPlanner(LocalPlanner&&) noexcept;
  LocalPlanner& operator=(LocalPlanner&&) noexcept;

  const PlannerConfig& config() const noexcept { return config_; }
  void set_config(const PlannerConfig& config);

  PlanResult plan(const PlanRequest& request);

  /// Size the work buffers (the A* search box of a horizon-long plan on
  /// `map`'s z extent) now, so that no plan() allocates them. plan() does it
  /// itself on its first call otherwise (outside the time budget).
  void reserve(const map::OccupancyMap& map);

 private:
  PlanResult plan_once(const PlanRequest& request, const CpuBudget& budget);
  PlanResult creep(const PlanRequest& request, const Vec3& goal);
  struct Impl;
  PlannerConfig config_;
  std::unique_ptr<Impl> impl_;
};

/// Safety check: the first time in [t0, t1] (sampled every `step` seconds,
/// and at t1) whose position is occupied on the (inflated) map, or none.
/// Unknown cells inside the map count as free; positions outside
/// map.bounds() count as collisions when `outside_is_collision` (the
/// planner's own final check uses true).
std::optional<double> first_collision(const spline::UniformBSpline& trajectory,
                                      const map::OccupancyMap& map, double t0, double t1, double step,
                                      bool outside_is_collision = true);

/// How far along its way (arc length) a plan from a start inside the
/// inflation, or on its edge with PlanRequest::leave_edge, may cross the
/// inflated band: one inflation and two cells [m].
inline double edge_leave_distance(const map::OccupancyMap& map) {
  return map.inflation() + 2.0 * map.resolution();
}

/// Where a trajectory that starts on the inflation's edge (an edge exit,
/// PlanRequest::leave_edge / PlanResult::left_edge) is out of the inflated
/// band it crosses: the first time, after entering the band, at which it is
/// free again, provided it got there within `leave_within` metres of arc
/// (edge_leave_distance(), the planner's) from its start on cells that are
/// not occupied on the raw map. -infinity
/// when it never enters the band, or does not leave it so. A drone flying
/// the exit checks the stretch before that time against sensed cells only
/// (the agent's own checks would otherwise stop every exit at once).
double edge_exit_time(const spline::UniformBSpline& trajectory, const map::OccupancyMap& map, double leave_within,
                      double step = 0.05);

/// The end of the stretch that PlannerConfig::seen_stopping_prefix keeps in
/// seen space, for a trajectory from `t0` at speed `v0` under the limits
/// v_max / a_max: t0 + seen_prefix_reaction + v / a_max (v = v0 below
/// seen_prefix_rest_speed, else v_max); -infinity when the rule is off.
/// The planner's final check and the agent's check of the trajectory it
/// flies share it.
double seen_stretch_end(const PlannerConfig& c, double t0, double v0, double v_max, double a_max);

/// Detour guides past the first obstacle that blocks the segment
/// start -> goal on `map` (inflated queries; `blocked` outside [z_lo, z_hi]
/// too): for each side (left / right of the travel direction, and over /
/// under when `t.vertical`), the first free point beside the blocked
/// stretch's middle, `t.detour_clearance` further out, within
/// `t.max_detour_distance`. Each guide is {detour point}; they are returned
/// in order of promise (length of start -> detour -> goal plus 4x its
/// blocked length), at most t.max_detours. Empty when the segment is free.
std::vector<Vec3List> propose_detours(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal,
                                      const PlannerConfig::Topology& t, double z_lo, double z_hi);

/// The hard altitude band of a plan [m]: the map's z bounds tightened by
/// the configured altitude limits, then moved in by the map's inflation
/// (floor and ceiling are surfaces like any obstacle) when the range
/// leaves room. Plans stay inside it.
void altitude_band(const map::OccupancyMap& map, const PlannerConfig& c, double& z_lo, double& z_hi);

/// The way out for a start inside the inflation (or the floor / ceiling
/// margin, between z_lo and z_hi): the nearest point, within the map's
/// inflation + 1 m, that is free with one cell of margin and reached
/// without crossing a raw obstacle (24 horizontal directions, up, down; a
/// slight preference toward `goal`). `start` itself when it is free; none
/// when no direction leads out.
std::optional<Vec3> exit_point(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, double z_lo,
                               double z_hi);

/// A trajectory that brakes from `s` to rest at constant deceleration
/// (<= max_acc per axis) starting at `t0`, degree 3: the safe stop when no
/// plan is usable. Empty on invalid input (non-finite state, max_acc <= 0).
spline::UniformBSpline braking_trajectory(const State& s, double t0, double max_acc);

/// Distance from x to the nearest raw-occupied cell (sensor evidence, no
/// inflation) within r, sampled on the map's grid around x; r when none is
/// nearer (0 when r <= 0). A start inside the inflation may only leave it
/// without coming closer to the evidence than it starts.
double raw_clearance(const map::OccupancyMap& map, const Vec3& x, double r);

/// A trajectory that stops along `trajectory`'s own path from `t0`: the
/// time is warped so that the path speed falls smoothly to 0 at tau = T
/// (phi' = 1 - 3x^2 + 2x^3, x = tau / T), T chosen so that the along-path
/// deceleration peaks at max_acc / 1.1 per axis; a cubic fit of the warped
/// curve at 0.1 s. The stop point is trajectory(t0 + T/2), 0.83 v^2 / a_max
/// along the path (a straight constant brake needs 0.5 v^2 / a_max). Where the path curves round an
/// obstacle this stays on the side the planner chose, where a straight
/// brake would cut the corner. Empty when t0 is outside the trajectory or
/// on invalid input.
spline::UniformBSpline stop_along(const spline::UniformBSpline& trajectory, double t0, double max_acc);

/// The stop a drone flies when no plan is usable, at `t0` from state `s`:
/// along its current `trajectory` (stop_along(), when the drone is within
/// 0.05 m of it) or a straight brake (braking_trajectory()), whichever
/// meets the map's obstacles later (first_collision(), 0.05 s steps), the
/// stop along the path when both are free; but never a stop along the path
/// that speeds the drone up (beyond a 0.3 m/s creep) while the brake is
/// free: stop_along() keeps the current acceleration at its start, and a
/// stop re-issued at every failed retry of a drone that was speeding up
/// kept it speeding up (E3 at 2 m/s, a drone collision;
/// docs/experiments.md). Empty when neither can be built.
std::optional<spline::UniformBSpline> choose_stop(const State& s, const spline::UniformBSpline* trajectory,
                                                  const map::OccupancyMap& map, double t0, double max_acc);

/// A close approach to another drone found by first_conflict().
struct Conflict {
  double time = 0.0;      ///< first sampled time with distance < min_distance [s]
  DroneId neighbour = -1; ///< whose trajectory
  double distance = 0.0;  ///< centre-to-centre distance then [m]
};

/// Safety check against the other drones: the first time in [t0, t1]
/// (sampled every `step` seconds, and at t1) at which `trajectory` comes
/// closer than `min_distance` + the neighbour's margin (centre to centre) to a
/// neighbour's trajectory evaluated at the same time (clamped to its
/// domain, i.e. a finished neighbour hovers at its end point), or none.
///
/// With `ConflictRule::kNoCloserThanAtStart`, a neighbour already closer
/// than its limit at t0 (distance d0) conflicts only where the trajectory
/// comes closer to it than d0 - 1 mm: two drones that find themselves too
/// close (a neighbour's plan changed, a late message) may separate, where
/// the strict rule refuses every plan from where they are (a pair of the
/// 64-drone grid stayed wedged 106 s at 0.497 m against a 0.5 m limit).
enum class ConflictRule { kStrict, kNoCloserThanAtStart };
std::optional<Conflict> first_conflict(const spline::UniformBSpline& trajectory,
                                       const std::vector<Neighbour>& neighbours, double t0, double t1,
                                       double step, double min_distance, ConflictRule rule = ConflictRule::kStrict);

}  // namespace vcore::opt
