// Behaviour of the local planner on analytic maps: free flight, a trunk on
// the straight line, reciprocal avoidance, time re-allocation, and bad
// configuration / requests (field named, status returned).
#include <gtest/gtest.h>

#include <optional>
#include <random>
#include <tuple>
#include <set>

#include "../resident.hpp"
#include "forest.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/opt.hpp"
#include "vcore/spline/fit.hpp"
#include "../../src/opt/work_units.hpp"

using namespace vcore;
using namespace vcore::opt;
using vcore::opt::test::CylinderMap;

namespace {

const Box3 kBounds(Vec3(-5, -15, 0), Vec3(45, 15, 3));

// Requests of the behaviour tests: what the planner plans, not how fast,
// so a generous CPU budget (a sanitizer build's first plan alone takes
// 5-13 ms). The budget's own tests build their requests themselves.
PlanRequest request(const map::OccupancyMap& map, Vec3 from, Vec3 to) {
  PlanRequest r;
  r.time_budget_ms = 1000.0;
  r.start_time = 10.0;
  r.start.position = from;
  r.local_goal = to;
  r.map = &map;
  return r;
}

double min_clearance(const spline::UniformBSpline& s, const CylinderMap& m) {
  double best = 1e9;
  for (double t = s.start_time(); t <= s.end_time(); t += 0.005) {
    const Vec3 x = s.position(t);
    for (const auto& c : m.cylinders()) best = std::min(best, std::hypot(x.x() - c.x, x.y() - c.y) - c.radius);
  }
  return best;
}

}  // namespace

TEST(LocalPlanner, FreeFlightReachesTheGoalWithinLimits) {
  CylinderMap map({}, kBounds, 0.3);
  LocalPlanner planner;
  const PlanResult r = planner.plan(request(map, Vec3(0, 0, 1), Vec3(5, 1, 1)));
  ASSERT_EQ(r.status, PlanStatus::kSafe) << r.reason << ": " << r.detail;
  const auto& s = r.trajectory;
  EXPECT_DOUBLE_EQ(s.start_time(), 10.0);
  EXPECT_LT((s.position(s.start_time()) - Vec3(0, 0, 1)).norm(), 1e-9);
  EXPECT_LT(s.velocity(s.start_time()).norm(), 1e-9);
  EXPECT_LT((s.position(s.end_time()) - Vec3(5, 1, 1)).norm(), 0.1);
  EXPECT_LT(s.velocity(s.end_time()).norm(), 0.2);
  EXPECT_LE(s.max_control_velocity(), 2.0 * 1.05);
  EXPECT_LE(s.max_control_acceleration(), 3.0 * 1.05);
  EXPECT_GT(r.iterations, 0);
  EXPECT_FALSE(r.costs.empty());
}

TEST(LocalPlanner, HorizonClipsTheGoal) {
  CylinderMap map({}, kBounds, 0.3);
  LocalPlanner planner;
  const PlanResult r = planner.plan(request(map, Vec3(0, 0, 1), Vec3(30, 0, 1)));
  ASSERT_NE(r.status, PlanStatus::kFailed) << r.detail;
  EXPECT_NEAR(r.local_goal.x(), 7.5, 1e-9);
  EXPECT_NEAR(r.trajectory.position(r.trajectory.end_time()).x(), 7.5, 0.2);
}

// A speed limit no acceleration can reach within the horizon (the
// literal eq. 9-10 once produced 379 539 m/s): refused at once, not a
// 55 000-point curve checked for seconds.
TEST(LocalPlanner, AnUnreachableSpeedLimitIsRefusedAtOnce) {
  CylinderMap map({}, kBounds, 0.3);
  LocalPlanner planner;
  PlanRequest q = request(map, Vec3(0, 0, 1), Vec3(30, 0, 1));
  q.max_vel = 4e5;
  q.time_budget_ms = 1e4;  // the budget is not what stops it
  const PlanResult r = planner.plan(q);
  EXPECT_EQ(r.status, PlanStatus::kFailed);
  EXPECT_EQ(r.reason, PlanFailure::kInvalidRequest) << r.detail;
  EXPECT_NE(r.detail.find("PlanRequest.max_vel"), std::string::npos) << r.detail;
  EXPECT_LT(r.cpu_ms, 100.0);
  q.max_vel = 3.0;  // a fast but reachable limit still plans
  EXPECT_NE(planner.plan(q).status, PlanStatus::kFailed);
}

TEST(LocalPlanner, StartStateIsKeptExactly) {
  CylinderMap map({}, kBounds, 0.3);
  LocalPlanner planner;
  PlanRequest q = request(map, Vec3(0, 0, 1), Vec3(8, 2, 1.5));
  q.start.velocity = Vec3(1.2, -0.4, 0.1);
  q.start.acceleration = Vec3(0.5, 1.0, -0.2);
  const PlanResult r = planner.plan(q);
  ASSERT_NE(r.status, PlanStatus::kFailed) << r.detail;
  const auto& s = r.trajectory;
  EXPECT_LT((s.velocity(s.start_time()) - q.start.velocity).norm(), 1e-9);
  EXPECT_LT((s.acceleration(s.start_time()) - q.start.acceleration).norm(), 1e-9);
}

TEST(LocalPlanner, AvoidsATrunkOnTheStraightLine) {
  for (double offset : {0.0, 0.1, -0.15}) {
    CylinderMap map({{3.0, offset, 0.4}}, kBounds, 0.3);
    LocalPlanner planner;
    const PlanResult r = planner.plan(request(map, Vec3(0, 0, 1), Vec3(6, 0, 1)));
    ASSERT_EQ(r.status, PlanStatus::kSafe) << "offset " << offset << " " << r.reason << ": " << r.detail;
    EXPECT_GT(min_clearance(r.trajectory, map), 0.3) << "offset " << offset;
    EXPECT_GT(r.front_end_ms, 0.0);
  }
}

TEST(LocalPlanner, KeepsClearOfANeighbour) {
  CylinderMap map({}, kBounds, 0.3);
  // The neighbour flies the mirror path: head-on along y = 0.
  ControlPoints qn(3, 12);
  for (int i = 0; i < 12; ++i) qn.col(i) = Vec3(6.0 - 0.55 * (i - 1), 0.05, 1.0);
  std::vector<Neighbour> nb{{1, spline::UniformBSpline(qn, 3, 0.3, 10.0)}};
  LocalPlanner planner;
  PlanRequest q = request(map, Vec3(0, 0, 1), Vec3(6, 0, 1));
  q.neighbours = &nb;
  const PlanResult r = planner.plan(q);
  ASSERT_NE(r.status, PlanStatus::kFailed) << r.detail;
  const auto& s = r.trajectory;
  double dmin = 1e9;
  for (double t = s.start_time(); t < s.start_time() + 0.66 * s.duration(); t += 0.01) {
    const Vec3 d = s.position(t) - nb[0].trajectory.position(t);
    dmin = std::min(dmin, std::hypot(d.x(), d.y()));
  }
  EXPECT_GT(dmin, 0.6);
}

// A drone that finds itself closer to a neighbour than conflict_distance
// (0.5 m) plans its way out: the final check accepts a plan that never comes
// closer than it is now (before, every plan from there failed and a pair of
// drones stayed wedged for 106 s); a neighbour it would close in on is still
// a conflict.
TEST(LocalPlanner, ADroneTooCloseToANeighbourPlansItsWayOut) {
  CylinderMap map({}, kBounds, 0.3);
  ControlPoints qn(3, 12);
  for (int i = 0; i < 12; ++i) qn.col(i) = Vec3(0.0, 0.45, 1.0);  // hovering 0.45 m to the side
  std::vector<Neighbour> nb{{1, spline::UniformBSpline(qn, 3, 0.3, 10.0)}};
  LocalPlanner planner;
  PlanRequest q = request(map, Vec3(0, 0, 1), Vec3(0, -4, 1));  // away from it
  q.neighbours = &nb;
  const PlanResult r = planner.plan(q);
  ASSERT_EQ(r.status, PlanStatus::kSafe) << r.reason << ": " << r.detail;
  const auto& s = r.trajectory;
  for (double t = s.start_time(); t < s.end_time(); t += 0.01)
    ASSERT_GE((s.position(t) - nb[0].trajectory.position(t)).norm(), 0.449) << "t = " << t;
  EXPECT_GT((s.position(s.end_time()) - nb[0].trajectory.position(s.end_time())).norm(), 3.0);
}

// A drone at 1.5 m/s toward space its map has not seen: where the unseen
// space begins within the stopping distance (0.2 s + v_max / a_max =
// 0.87 s of the plan, more than 1 m here) the plan is refused; farther off,
// or with the rule off, unknown space is free. A drone at rest may start
// toward it (its own speed sets the stretch).
TEST(LocalPlanner, UnseenSpaceWithinTheStoppingDistanceIsRefused) {
  auto plan = [](double unknown_beyond, double speed, bool rule) {
    CylinderMap map({}, kBounds, 0.3);
    map.unknown_beyond_x = unknown_beyond;
    PlannerConfig pc;
    pc.seen_stopping_prefix = rule;
    LocalPlanner planner(pc);
    PlanRequest q = request(map, Vec3(0, 0, 1), Vec3(6, 0, 1));
    q.start.velocity = Vec3(speed, 0, 0);
    return planner.plan(q);
  };
  const PlanResult near = plan(0.8, 1.5, true);
  EXPECT_EQ(near.status, PlanStatus::kFailed);
  EXPECT_EQ(near.reason, PlanFailure::kCollision);
  EXPECT_NE(near.detail.find("unseen space within the stopping distance"), std::string::npos) << near.detail;
  const PlanResult far = plan(4.0, 1.5, true);
  EXPECT_EQ(far.status, PlanStatus::kSafe) << far.detail;
  EXPECT_GT(far.trajectory.position(far.trajectory.end_time()).x(), 4.0) << "on into the unknown beyond the stretch";
  EXPECT_EQ(plan(0.8, 1.5, false).status, PlanStatus::kSafe);
  const PlanResult rest = plan(0.8, 0.0, true);
  EXPECT_EQ(rest.status, PlanStatus::kSafe) << rest.detail;
}

TEST(LocalPlanner, TimeReallocationStretchesAnInfeasibleResult) {
  CylinderMap map({}, kBounds, 0.3);
  LocalPlanner planner;
  // Flying away from a near goal: the guess's timing cannot turn round
  // within a_max, so the first result is too aggressive.
  PlanRequest q = request(map, Vec3(0, 0, 1), Vec3(4, 0, 1));
  q.start.velocity = Vec3(-1.5, 0, 0);
  const double dt0 = 1.5 * PlannerConfig{}.control_point_spacing / 2.0;
  const PlanResult r = planner.plan(q);
  ASSERT_NE(r.status, PlanStatus::kFailed) << r.detail;
  EXPECT_TRUE(r.time_reallocated);
  EXPECT_GT(r.knot_span, dt0);
  EXPECT_LE(r.trajectory.max_control_velocity(), 2.0 * 1.05);
  EXPECT_LE(r.trajectory.max_control_acceleration(), 3.0 * 1.05);
}

TEST(LocalPlanner, BadRequestsAreStatuses) {
  CylinderMap map({{3.0, 0.0, 0.4}}, kBounds, 0.3);
  LocalPlanner planner;
  PlanRequest q = request(map, Vec3(3.0, 0.1, 1), Vec3(6, 0, 1));
  EXPECT_EQ(planner.plan(q).reason, PlanFailure::kStartInObstacle);
  q = request(map, Vec3(0, 0, 1), Vec3(60, 0, 1));
  EXPECT_EQ(planner.plan(q).reason, PlanFailure::kGoalOutsideMap);
  q = request(map, Vec3(0, 0, 1), Vec3(6, 0, 1));
  q.start.velocity.x() = std::nan("");
  PlanResult r = planner.plan(q);
  EXPECT_EQ(r.status, PlanStatus::kFailed);
  EXPECT_EQ(r.reason, PlanFailure::kInvalidRequest);
  EXPECT_NE(r.detail.find("PlanRequest.start"), std::string::npos) << r.detail;
  q = request(map, Vec3(0, 0, 1), Vec3(6, 0, 1));
  q.map = nullptr;
  EXPECT_EQ(planner.plan(q).reason, PlanFailure::kInvalidRequest);
  q = request(map, Vec3(0, 0, 1), Vec3(6, 0, 1));
  q.max_vel = -1.0;
  EXPECT_EQ(planner.plan(q).reason, PlanFailure::kInvalidRequest);
  q = request(map, Vec3(0, 0, 1), Vec3(3.0, 0.0, 1));  // goal inside the trunk
  EXPECT_EQ(planner.plan(q).reason, PlanFailure::kGoalInObstacle);
}

TEST(PlannerConfig, InvalidFieldsAreNamed) {
  auto field_of = [](PlannerConfig c) {
    try {
      LocalPlanner p(c);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string();
  };
  PlannerConfig c;
  EXPECT_EQ(field_of(c), "");
  c.max_vel = 0.0;
  EXPECT_EQ(field_of(c), "PlannerConfig.max_vel");
  c = {};
  c.max_acc = -1.0;
  EXPECT_EQ(field_of(c), "PlannerConfig.max_acc");
  c = {};
  c.degree = 0;
  EXPECT_EQ(field_of(c), "PlannerConfig.degree");
  c = {};
  c.control_point_spacing = 0.0;  // zero knot span
  EXPECT_EQ(field_of(c), "PlannerConfig.control_point_spacing");
  c = {};
  c.lambda_c = std::nan("");
  EXPECT_EQ(field_of(c), "PlannerConfig.lambda_c");
  c = {};
  c.solver.memory = 0;
  EXPECT_EQ(field_of(c), "SolverConfig.memory");
  c = {};
  c.weight_raise_factor = 1.0;  // a raise that raises nothing
  EXPECT_EQ(field_of(c), "PlannerConfig.weight_raise_factor");
  c = {};
  c.reallocation_feasibility_factor = 0.5;
  EXPECT_EQ(field_of(c), "PlannerConfig.reallocation_feasibility_factor");
  c = {};
  c.astar.resolution = 0.0;
  EXPECT_EQ(field_of(c), "AStarConfig.resolution");
  c = {};
  c.time_budget_ms = 0.0;
  EXPECT_EQ(field_of(c), "PlannerConfig.time_budget_ms");
  c = {};
  c.approximate_limit_ratio = 0.99;  // would call a curve within its limits a failure
  EXPECT_EQ(field_of(c), "PlannerConfig.approximate_limit_ratio");
  c = {};
  c.check_speed_factor = std::nan("");
  EXPECT_EQ(field_of(c), "PlannerConfig.check_speed_factor");
  c = {};
  c.seen_prefix_reaction = -0.1;
  EXPECT_EQ(field_of(c), "PlannerConfig.seen_prefix_reaction");
  c = {};
  c.seen_prefix_rest_speed = std::nan("");
  EXPECT_EQ(field_of(c), "PlannerConfig.seen_prefix_rest_speed");
  c = {};
  c.time_budget_ms = -1.0;
  EXPECT_EQ(field_of(c), "PlannerConfig.time_budget_ms");
  c.time_budget_ms = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(c), "PlannerConfig.time_budget_ms");
  c = {};
  c.min_altitude = std::nan("");
  EXPECT_EQ(field_of(c), "PlannerConfig.min_altitude");
  c = {};
  c.max_altitude = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(c), "PlannerConfig.max_altitude");
  c = {};
  c.min_altitude = 2.0;
  c.max_altitude = 1.0;
  EXPECT_EQ(field_of(c), "PlannerConfig.max_altitude");
  c = {};
  c.topology.max_detours = 9;
  EXPECT_EQ(field_of(c), "PlannerConfig.topology.max_detours");
  c = {};
  c.altitude_margin = -0.1;
  EXPECT_EQ(field_of(c), "PlannerConfig.altitude_margin");
}

TEST(ProposeDetours, BothSidesOverAndUnderAFreeLineHasNone) {
  const Box3 bounds(Vec3(-5, -15, 0), Vec3(45, 15, 6));
  CylinderMap trunk({{3.0, 0.0, 0.4}}, bounds, 0.3);
  PlannerConfig::Topology t;
  // A cylinder spans the full height: sideways only (over and under are
  // blocked up to max_detour_distance, the bounds end first).
  auto d = propose_detours(trunk, Vec3(0, 0, 1), Vec3(6, 0, 1), t, 0.0, 6.0);
  ASSERT_EQ(d.size(), 2u);
  for (const Vec3List& g : d) {
    ASSERT_EQ(g.size(), 1u);
    EXPECT_FALSE(trunk.is_occupied(g[0]));
    EXPECT_NEAR(std::abs(g[0].y()), 0.7 + t.detour_clearance, 0.1);  // first free + clearance
    EXPECT_NEAR(g[0].x(), 3.0, 0.1);
  }
  EXPECT_LT(d[0][0].y() * d[1][0].y(), 0.0);  // one each side
  EXPECT_TRUE(propose_detours(trunk, Vec3(0, 2, 1), Vec3(6, 2, 1), t, 0.0, 6.0).empty());
  // A box that leaves room above and below: four ways, the shortest first.
  struct BoxMap final : map::OccupancyMap {
    map::CellState state(const Vec3& p) const override {
      if (!bounds().contains(p)) return map::CellState::kUnknown;
      const bool in = std::abs(p.x() - 3) < 0.5 && std::abs(p.y()) < 1.5 && p.z() > 1.6 && p.z() < 3.4;
      return in ? map::CellState::kOccupied : map::CellState::kFree;
    }
    map::CellState raw_state(const Vec3& p) const override { return state(p); }
    double resolution() const override { return 0.1; }
    Box3 bounds() const override { return Box3(Vec3(-5, -15, 0), Vec3(45, 15, 6)); }
    double inflation() const override { return 0.0; }
    map::RayHit raycast(const Vec3&, const Vec3& to, bool) const override { return {false, map::CellState::kFree, to, 0}; }
  } box;
  d = propose_detours(box, Vec3(0, 0, 2.5), Vec3(6, 0, 2.5), t, 0.0, 6.0);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_GT(std::abs(d[0][0].z() - 2.5), 0.8);  // over or under (1.3 m) beats sideways (1.9 m)
  t.vertical = false;
  EXPECT_EQ(propose_detours(box, Vec3(0, 0, 2.5), Vec3(6, 0, 2.5), t, 0.0, 6.0).size(), 2u);
  // Altitude limits remove the way under.
  t.vertical = true;
  d = propose_detours(box, Vec3(0, 0, 2.5), Vec3(6, 0, 2.5), t, 1.7, 6.0);
  EXPECT_EQ(d.size(), 3u);
  t.max_detours = 1;
  EXPECT_EQ(propose_detours(box, Vec3(0, 0, 2.5), Vec3(6, 0, 2.5), t, 0.0, 6.0).size(), 1u);
}

TEST(LocalPlanner, ABlockedFirstGuessIsSavedByAnotherTopology) {
  // A wall of trunks across the straight line with one 0.9 m gap off it:
  // the first guess fails; a detour (or the A* guess) gets through.
  std::vector<test::Cylinder> wall;
  for (double y = -6.0; y <= 6.01; y += 1.2)
    if (std::abs(y - 2.4) > 0.1) wall.push_back({4.0, y, 0.3});
  CylinderMap map(wall, kBounds, 0.3);
  PlannerConfig pc;
  pc.time_budget_ms = 200.0;  // not the point here
  LocalPlanner planner(pc);
  const PlanResult r = planner.plan(request(map, Vec3(0, 0, 1), Vec3(8, 0, 1)));
  ASSERT_EQ(r.status, PlanStatus::kSafe) << r.detail;
  EXPECT_GE(r.guesses, 1);
  for (double t = r.trajectory.start_time(); t <= r.trajectory.end_time(); t += 0.01)
    ASSERT_FALSE(map.is_occupied(r.trajectory.position(t))) << t;
}

TEST(LocalPlanner, ANarrowGapIsCreptThroughWhenNoOptimizedCurveFits) {
  // A closed wall of trunks with one gap off the straight line that the
  // inflated map keeps open by 0.24 m (the trunks' surfaces 0.84 m apart,
  // 0.3 m inflation): too narrow for a smooth optimized curve with control
  // points 0.4 m apart (EGO-Swarm's d_cp) to bend into (the default 0.2 m
  // flies it, and gaps down to 0.14 m); the last resort follows the A* path through it slowly, at rest
  // at its end, and every sample of it is free.
  std::vector<test::Cylinder> wall;
  for (double y = -6.0; y <= 6.01; y += 0.5)
    if (std::abs(y - 1.5) > 0.6) wall.push_back({3.0, y, 0.3});
  wall.push_back({3.0, 1.5 - 0.72, 0.3});
  wall.push_back({3.0, 1.5 + 0.72, 0.3});
  CylinderMap map(wall, kBounds, 0.3);
  PlannerConfig pc;
  pc.control_point_spacing = 0.4;
  pc.max_vel = 1.5;
  pc.creep.enabled = true;
  LocalPlanner planner(pc);
  PlanRequest q = request(map, Vec3(1.8, 0.0, 1), Vec3(5, 0.0, 1));
  // Not on a first try (a drone in flight keeps its optimized plans)...
  EXPECT_FALSE(planner.plan(q).crept);
  // ...after two failed plans in a row.
  q.attempt = pc.creep.min_attempt;
  const PlanResult r = planner.plan(q);
  ASSERT_EQ(r.status, PlanStatus::kSafe) << r.detail;
  ASSERT_TRUE(r.crept) << "the optimizer flew the gap itself (guess " << r.guess << "): this test needs a narrower one";
  EXPECT_GT(r.trajectory.position(r.trajectory.end_time()).x(), 3.3) << "through the gap";
  double v_peak = 0.0;
  for (double t = r.trajectory.start_time(); t <= r.trajectory.end_time(); t += 0.005) {
    ASSERT_FALSE(map.is_occupied(r.trajectory.position(t))) << t;
    v_peak = std::max(v_peak, r.trajectory.velocity(t).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(v_peak, pc.creep.speed + 1e-6);
  EXPECT_LT(r.trajectory.velocity(r.trajectory.end_time()).norm(), 1e-9) << "at rest at its end";
  EXPECT_LE(r.trajectory.position(r.trajectory.start_time()).x(), 1.8 + 1e-9);
  // Switched off: no creep, and this request has no safe plan.
  pc.creep.enabled = false;
  LocalPlanner off(pc);
  const PlanResult r2 = off.plan(q);
  EXPECT_FALSE(r2.crept);
  EXPECT_NE(r2.status, PlanStatus::kSafe);
  PlannerConfig bad;
  bad.creep.speed = 0.0;
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = PlannerConfig{};
  bad.creep.length = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = PlannerConfig{};
  bad.creep.budget_share = 1.0;
  EXPECT_THROW(bad.validate(), ConfigError);
  bad = PlannerConfig{};
  bad.creep.min_attempt = -1;
  EXPECT_THROW(bad.validate(), ConfigError);
}

namespace {
// A dense forest (200 trunks) of the forest flights, fully known.
struct DenseForest {
  test::FlightConfig fc;
  map::VoxelGrid grid{test::forest_grid_config()};
  DenseForest() { test::fill_grid(grid, test::make_forest(3, {fc.start, fc.goal}, 200)); }
  // From every 1.5 m along the line (outside the trunks) to the goal.
  std::vector<PlanRequest> requests() const {
    std::vector<PlanRequest> out;
    for (double x = 0.0; x < 30.0; x += 1.5) {
      PlanRequest q;
      q.start.position = Vec3(x, 0, 1);
      if (grid.is_occupied(q.start.position)) continue;
      q.local_goal = fc.goal;
      q.map = &grid;
      out.push_back(q);
    }
    return out;
  }
};
}  // namespace

TEST(LocalPlanner, TheTimeBudgetBoundsEveryPlan) {
  // Dense forest requests with a tiny budget: plan() returns within the
  // budget plus one solve's overrun, never unbounded, and says so.
  const DenseForest forest;
  const map::VoxelGrid& grid = forest.grid;
  PlannerConfig pc;
  pc.time_budget_ms = 0.2;
  LocalPlanner planner(pc);
  {
    // The first plan sizes the A* buffers (a one-off, bounded by the
    // search box, not by the budget): warm them as a flight's first plan does.
    PlanRequest warm;
    warm.start.position = Vec3(0, 0, 1);
    warm.local_goal = Vec3(7.5, 0, 1);
    warm.map = &grid;
    LocalPlanner(PlannerConfig{}).plan(warm);
    planner.plan(warm);
  }
  int exhausted = 0;
  for (const PlanRequest& q : forest.requests()) {
    const double x = q.start.position.x();
    const PlanResult r = planner.plan(q);
    EXPECT_LT(r.cpu_ms, pc.time_budget_ms + 2.0) << "x " << x << ": " << r.detail << " guess " << r.guess_ms
                                                 << " solve " << r.solve_ms << " check " << r.check_ms
                                                 << " front end " << r.front_end_ms << " guesses " << r.guesses;
    if (r.budget_exhausted) ++exhausted;
    if (r.status == PlanStatus::kFailed && r.budget_exhausted) {
      EXPECT_EQ(r.reason, PlanFailure::kTimeBudget) << r.detail;
    }
    // The parts never add up to more than the whole; they account for it
    // when the plan ran unpreempted (its wall time about its CPU time: on
    // a loaded machine the scheduler's gaps fall between the parts).
    const double parts = r.guess_ms + r.solve_ms + r.check_ms;
    EXPECT_LE(parts, r.compute_ms + 0.05);
    if (r.compute_ms < r.cpu_ms + 0.1) {
      EXPECT_NEAR(parts, r.compute_ms, 0.05 + 0.2 * r.compute_ms);
    }
  }
  EXPECT_GT(exhausted, 0);
}

TEST(LocalPlanner, AWorkBudgetMakesABudgetCutPlanRepeatable) {
  // The same dense-forest requests planned again and again under a small
  // budget: with BudgetClock::kWork every result is the same (the budget
  // is cut at the same point of the same work), with plans the budget
  // did cut among them, and the work counted stays near the budget.
  const DenseForest forest;
  PlannerConfig pc;
  pc.time_budget_ms = 0.3;
  pc.budget_clock = BudgetClock::kWork;
  int cut = 0, compared = 0;
  for (const PlanRequest& q : forest.requests()) {
    const double x = q.start.position.x();
    std::optional<PlanResult> first;
    for (int rep = 0; rep < 3; ++rep) {
      LocalPlanner planner(pc);  // a fresh planner: nothing carried over
      const PlanResult r = planner.plan(q);
      if (!first) {
        first = r;
        if (r.budget_exhausted) ++cut;
        // One evaluation, expansion batch or check past the budget at most.
        EXPECT_LT(r.work_ms, pc.time_budget_ms + 0.1) << "x " << x;
        continue;
      }
      ++compared;
      EXPECT_EQ(r.status, first->status) << "x " << x;
      EXPECT_EQ(r.reason, first->reason) << "x " << x;
      EXPECT_EQ(r.evaluations, first->evaluations) << "x " << x;
      EXPECT_EQ(r.guesses, first->guesses) << "x " << x;
      EXPECT_DOUBLE_EQ(r.work_ms, first->work_ms) << "x " << x;
      ASSERT_EQ(r.trajectory.empty(), first->trajectory.empty()) << "x " << x;
      if (!r.trajectory.empty()) {
        EXPECT_EQ(r.trajectory.control_points(), first->trajectory.control_points()) << "x " << x;
      }
    }
  }
  EXPECT_GT(cut, 0) << "no plan was cut by the budget: the test shows nothing";
  EXPECT_GT(compared, 10);
  EXPECT_STREQ(to_string(BudgetClock::kWork), "work");
  EXPECT_STREQ(to_string(BudgetClock::kCpuTime), "cpu");
}

namespace {

// Three trunks round the start, 120 degrees apart, `d` from it: the start is
// free, the inflated map closes every gap between the trunks.
struct Pocket {
  std::vector<test::Cylinder> trunks;
  map::VoxelGrid grid{test::forest_grid_config()};
  Vec3 start{10.0, 0.0, 1.5};
  Pocket(double d, double r) {
    for (int k = 0; k < 3; ++k) {
      const double a = M_PI / 3.0 + 2.0 * M_PI * k / 3.0;  // one gap straight ahead (+x)
      trunks.push_back({start.x() + d * std::cos(a), start.y() + d * std::sin(a), r});
    }
    test::fill_grid(grid, trunks);
  }
  double true_clearance(const spline::UniformBSpline& s) const {
    double best = 1e9;
    for (double t = s.start_time(); t <= s.end_time(); t += 0.002) {
      const Vec3 x = s.position(t);
      for (const auto& c : trunks) best = std::min(best, std::hypot(x.x() - c.x, x.y() - c.y) - c.radius);
    }
    return best;
  }
};

}  // namespace

TEST(LocalPlanner, ADroneTheMapClosedInAroundLeavesAcrossTheInflatedBandWhenAllowed) {
  // The start sits in a free pocket: every way out crosses inflated cells,
  // through gaps the inflation closed but a body passes. A free start is
  // checked strictly (no plan); with leave_edge the plan crosses the band
  // and keeps a body's clearance from the true trunks.
  const Pocket pk(0.78, 0.35);  // gaps of 0.65 m between the trunks
  ASSERT_EQ(pk.grid.state(pk.start), map::CellState::kFree);
  PlanRequest q = request(pk.grid, pk.start, pk.start + Vec3(4, 0, 0));
  LocalPlanner planner;
  const PlanResult strict = planner.plan(q);
  EXPECT_EQ(strict.status, PlanStatus::kFailed) << "the pocket is closed on the inflated map";
  EXPECT_FALSE(strict.left_edge);
  q.leave_edge = true;
  const PlanResult out = planner.plan(q);
  ASSERT_NE(out.status, PlanStatus::kFailed) << out.reason << ": " << out.detail;
  EXPECT_TRUE(out.left_edge);
  EXPECT_GT(pk.true_clearance(out.trajectory), 0.2) << "a 0.2 m body clears the trunks";
  EXPECT_GT((out.trajectory.position(out.trajectory.end_time()) - pk.start).norm(), 1.0) << "it left the pocket";
}

TEST(LocalPlanner, LeavingTheEdgeNeverGoesDeeperThanTheStart) {
  // Gaps too narrow to cross without coming closer to the trunks than the
  // start is (less half a cell): no plan, with leave_edge or without.
  const Pocket pk(0.80, 0.40);  // gaps of 0.59 m
  ASSERT_EQ(pk.grid.state(pk.start), map::CellState::kFree);
  PlanRequest q = request(pk.grid, pk.start, pk.start + Vec3(4, 0, 0));
  q.leave_edge = true;
  LocalPlanner planner;
  const PlanResult r = planner.plan(q);
  EXPECT_EQ(r.status, PlanStatus::kFailed) << r.detail << ", clearance " << pk.true_clearance(r.trajectory);
}

TEST(LocalPlanner, FloorAndCeilingHoldThePlan) {
  // A goal just above the floor and one just under the ceiling: the plan
  // keeps between them (map z in [0, 3], inflation 0.3: hard band [0.3, 2.7]).
  CylinderMap map({}, kBounds, 0.3);
  PlannerConfig pc;
  LocalPlanner planner(pc);
  for (double gz : {0.05, 2.95}) {
    const PlanResult r = planner.plan(request(map, Vec3(0, 0, 1.5), Vec3(6, 0, gz)));
    ASSERT_NE(r.status, PlanStatus::kFailed) << gz << ": " << r.detail;
    for (double t = r.trajectory.start_time(); t <= r.trajectory.end_time(); t += 0.01) {
      EXPECT_GE(r.trajectory.position(t).z(), 0.3 - 1e-6) << gz;
      EXPECT_LE(r.trajectory.position(t).z(), 2.7 + 1e-6) << gz;
    }
  }
  // Integrator's limits tighten the band; a start below it climbs out.
  pc.min_altitude = 1.0;
  pc.max_altitude = 2.0;
  planner.set_config(pc);
  const PlanResult r = planner.plan(request(map, Vec3(0, 0, 1.1), Vec3(6, 0, 0.5)));
  ASSERT_NE(r.status, PlanStatus::kFailed) << r.detail;
  EXPECT_GE(r.trajectory.position(r.trajectory.end_time()).z(), 1.3 - 0.05);
  // A drone that sank into the floor's margin plans its way up and out.
  pc = {};
  planner.set_config(pc);
  const PlanResult up = planner.plan(request(map, Vec3(0, 0, 0.15), Vec3(6, 0, 1.0)));
  ASSERT_NE(up.status, PlanStatus::kFailed) << up.detail;
  EXPECT_TRUE(up.started_blocked);
  EXPECT_GE(up.trajectory.position(up.trajectory.end_time()).z(), 0.3);
}

// Stopping along a curved path: the stop stays on the path (where a
// straight brake leaves it), starts in the current state, ends at rest
// about where the warp says, within the acceleration limit.
TEST(StopAlong, StaysOnTheCurvedPathAndStops) {
  // A quarter circle of radius 3 m at 1.5 m/s, sampled into a B-spline.
  Vec3List w;
  const double R = 3.0, v = 1.5, dt = 0.1;
  for (int k = 0; k <= 60; ++k) {
    const double a = v * k * dt / R;
    w.push_back(Vec3(R * std::sin(a), R * (1.0 - std::cos(a)), 1.0));
  }
  spline::FitConfig fc;
  fc.knot_span = dt;
  fc.start_velocity = Vec3(v, 0, 0);
  const spline::UniformBSpline path = spline::fit_waypoints(w, fc);
  const double t0 = 1.0;
  const spline::UniformBSpline st = stop_along(path, t0, 3.0);
  ASSERT_FALSE(st.empty());
  EXPECT_NEAR((st.position(t0) - path.position(t0)).norm(), 0.0, 0.02);
  EXPECT_NEAR((st.velocity(t0) - path.velocity(t0)).norm(), 0.0, 0.1);
  EXPECT_LT(st.velocity(st.end_time()).norm(), 1e-3);
  EXPECT_LE(st.max_control_acceleration(), 3.0 * 1.25) << "fit of the warped curve";
  // Every point of the stop lies on the circle (within 3 cm); the straight
  // brake from the same state leaves it.
  double worst = 0.0;
  for (double t = t0; t <= st.end_time(); t += 0.02) {
    const Vec3 p = st.position(t);
    worst = std::max(worst, std::abs((p - Vec3(0, R, 1.0)).head<2>().norm() - R));
  }
  EXPECT_LT(worst, 0.03);
  State s{path.position(t0), path.velocity(t0), path.acceleration(t0)};
  const spline::UniformBSpline b = braking_trajectory(s, t0, 3.0);
  const Vec3 pb = b.position(b.end_time());
  EXPECT_GT(std::abs((pb - Vec3(0, R, 1.0)).head<2>().norm() - R), 0.02);
  EXPECT_TRUE(stop_along(path, path.end_time() + 1.0, 3.0).empty());
  EXPECT_TRUE(stop_along(path, t0, 0.0).empty());
}

// The stop chosen when no plan is usable never speeds the drone up while
// the straight brake is free: a drone speeding up along its trajectory
// (1.5 m/s, +3 m/s^2) whose stop is re-issued every 0.05 s (its retries
// failing) slows from the first stop on and comes to rest. Before, the
// stop along the path (it keeps the current acceleration at its start) was
// taken whenever both were free, and re-issued it held the drone at speed
// (E3 at 2 m/s, seed 13: a drone collision). Where the brake meets an
// obstacle the path avoids, the stop along the path is still the one.
namespace {
/// A known-free 0.1 m grid over x in [-2, 30], |y| <= 6, z in [0, 3], 0.3 m inflation.
map::VoxelGrid free_corridor_grid() {
  map::VoxelGridConfig gc;
  gc.bounds = Box3(Vec3(-2, -6, 0), Vec3(30, 6, 3));
  gc.resolution = 0.1;
  gc.inflation = 0.3;
  map::VoxelGrid m(gc);
  m.fill(map::CellState::kFree);
  return m;
}
}  // namespace

TEST(ChooseStop, NeverSpeedsUpWhileTheBrakeIsFree) {
  map::VoxelGrid free_map = free_corridor_grid();
  Vec3List w;
  for (int k = 0; k <= 60; ++k) {
    const double u = 0.1 * k;
    w.push_back(Vec3(1.5 * u + 1.5 * u * u, 0, 1));
  }
  spline::FitConfig fc;
  fc.knot_span = 0.1;
  fc.start_velocity = Vec3(1.5, 0, 0);
  fc.end_velocity = Vec3(1.5 + 3.0 * 6.0, 0, 0);
  spline::UniformBSpline tr = spline::fit_waypoints(w, fc);
  double t = 0.5;
  const double v0 = tr.velocity(t).norm();
  ASSERT_GT(tr.acceleration(t).x(), 2.0);
  double fastest = 0.0;
  for (int k = 0; k < 40; ++k, t += 0.05) {
    const State s{tr.position(t), tr.velocity(t), tr.acceleration(t)};
    const auto stop = choose_stop(s, &tr, free_map, t, 3.0);
    ASSERT_TRUE(stop.has_value());
    tr = *stop;
    for (double u = t; u <= t + 0.05; u += 0.01) fastest = std::max(fastest, tr.velocity(u).norm());
  }
  EXPECT_LE(fastest, v0 + 1e-3) << "the stop sped the drone up";
  EXPECT_LT(tr.velocity(t).norm(), 0.05) << "not at rest 2 s after the first stop";

  // A path that turns left before a wall straight ahead (3 m/s along
  // y = -1, a quarter circle of 1 m up to (2.6, 0), then along +y): the
  // brake would meet the wall, the stop along the path does not, so it is
  // the one, even while the drone speeds up.
  map::VoxelGrid walled = free_corridor_grid();
  for (double y = -5.95; y < -1.2; y += 0.1)
    for (double z = 0.05; z < 3.0; z += 0.1) walled.set_occupied(Vec3(2.65, y, z));
  auto on_path = [](double a) -> Vec3 {
    const double arc = 0.5 * M_PI;
    if (a <= 1.6) return Vec3(a, -1.0, 1.0);
    if (a <= 1.6 + arc) return Vec3(1.6 + std::sin(a - 1.6), -std::cos(a - 1.6), 1.0);
    return Vec3(2.6, a - 1.6 - arc, 1.0);
  };
  Vec3List wc;
  for (int k = 0; k <= 30; ++k) wc.push_back(on_path(0.3 * k));
  fc.start_velocity = Vec3(3.0, 0, 0);
  fc.end_velocity.reset();
  const spline::UniformBSpline turn = spline::fit_waypoints(wc, fc);
  const double tt = 0.4;
  const State st{turn.position(tt), turn.velocity(tt), turn.acceleration(tt)};
  ASSERT_GT(st.velocity.x(), 2.5);
  const auto along = choose_stop(st, &turn, walled, tt, 3.0);
  ASSERT_TRUE(along.has_value());
  EXPECT_FALSE(first_collision(*along, walled, tt, along->end_time(), 0.05).has_value());
  EXPECT_TRUE(first_collision(braking_trajectory(st, tt, 3.0), walled, tt, 10.0, 0.05).has_value())
      << "the geometry should put the wall in the brake's way";
}

// A stop re-issued along the stop before it every 0.05 s (a drone whose
// retries keep failing), from a trajectory that was speeding up: the
// re-issued stops keep braking and the drone is at rest no later than the
// first stop alone would have it.
TEST(StopAlong, ReissuedEveryRetryStillStops) {
  Vec3List w;
  for (int k = 0; k <= 80; ++k) { const double u = 0.1 * k; w.push_back(Vec3(1.5 * u + 0.5 * 1.0 * u * u, 0, 1)); }
  spline::FitConfig fc;
  fc.knot_span = 0.1;
  fc.start_velocity = Vec3(1.5, 0, 0);
  fc.end_velocity = Vec3(1.5 + 8.0, 0, 0);
  spline::UniformBSpline tr = spline::fit_waypoints(w, fc);
  double t = 1.0;
  const double once_rest = stop_along(tr, t, 3.0).end_time();
  for (int k = 0; k < 60; ++k, t += 0.05) {
    spline::UniformBSpline next = stop_along(tr, t, 3.0);
    ASSERT_FALSE(next.empty());
    tr = next;
  }
  ASSERT_LT(once_rest, t);
  EXPECT_LT(tr.velocity(once_rest).norm(), 0.05);
}

TEST(BrakingTrajectory, StopsWithinTheAccelerationLimit) {
  State s;
  s.position = Vec3(1, 2, 1);
  s.velocity = Vec3(1.5, -0.5, 0.2);
  const spline::UniformBSpline b = braking_trajectory(s, 4.0, 3.0);
  ASSERT_FALSE(b.empty());
  EXPECT_NEAR((b.position(4.0) - s.position).norm(), 0.0, 1e-6);
  EXPECT_NEAR((b.velocity(4.0) - s.velocity).norm(), 0.0, 1e-6);
  EXPECT_LT(b.velocity(b.end_time()).norm(), 1e-6);
  EXPECT_LE(b.max_control_acceleration(), 3.0 * (1.0 + 1e-9));
  State bad = s;
  bad.velocity.x() = std::nan("");
  EXPECT_TRUE(braking_trajectory(bad, 0.0, 3.0).empty());
  EXPECT_TRUE(braking_trajectory(s, 0.0, 0.0).empty());
}

TEST(FirstCollision, FindsTheFirstOccupiedTime) {
  CylinderMap map({{3.0, 0.0, 0.4}}, kBounds, 0.0);
  ControlPoints q(3, 8);
  for (int i = 0; i < 8; ++i) q.col(i) = Vec3(i - 1.0, 0, 1);  // 1 m per second, straight through
  spline::UniformBSpline s(q, 3, 1.0, 0.0);
  const auto t = first_collision(s, map, 0.0, s.end_time(), 0.01);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(s.position(*t).x(), 2.6, 0.02);
  EXPECT_FALSE(first_collision(s, map, 0.0, 1.0, 0.01).has_value());
}

TEST(AStar, FindsAPathAroundAWall) {
  std::vector<test::Cylinder> wall;
  for (double y = -2; y <= 2; y += 0.2) wall.push_back({2.0, y, 0.15});
  CylinderMap map(wall, Box3(Vec3(-2, -6, 0), Vec3(6, 6, 2)), 0.2);
  AStar astar;
  Vec3List path;
  ASSERT_EQ(astar.search(map, Vec3(0, 0, 1), Vec3(4, 0, 1), path), AStarStatus::kFound);
  EXPECT_EQ(path.front(), Vec3(0, 0, 1));
  EXPECT_EQ(path.back(), Vec3(4, 0, 1));
  for (const Vec3& x : path) EXPECT_FALSE(map.is_occupied(x)) << x.transpose();
  for (std::size_t i = 1; i < path.size(); ++i) EXPECT_LT((path[i] - path[i - 1]).norm(), 0.3);
  // Fully blocked in the box: no path.
  AStarConfig tight;
  tight.margin = 0.5;
  AStar small(tight);
  EXPECT_NE(small.search(map, Vec3(0, 0, 1), Vec3(4, 0, 1), path), AStarStatus::kFound);
}

namespace {
/// The same map behind the generic interface (not a VoxelGrid): the A*
/// reads it by coordinates, as it reads an OctoMap.
class Forwarding final : public map::OccupancyMap {
 public:
  explicit Forwarding(const map::OccupancyMap& m) : m_(m) {}
  map::CellState state(const Vec3& p) const override { return m_.state(p); }
  map::CellState raw_state(const Vec3& p) const override { return m_.raw_state(p); }
  double resolution() const override { return m_.resolution(); }
  Box3 bounds() const override { return m_.bounds(); }
  double inflation() const override { return m_.inflation(); }
  map::RayHit raycast(const Vec3& a, const Vec3& b, bool u) const override { return m_.raycast(a, b, u); }

 private:
  const map::OccupancyMap& m_;
};

/// Searches between trunks of a seeded forest: from x = 3 to x = 9 across it.
struct ForestQueries {
  map::VoxelGrid grid{test::forest_grid_config()};
  std::vector<std::pair<Vec3, Vec3>> queries;
  ForestQueries() {
    const auto trunks = test::make_forest(7, {Vec3(0, 0, 1)}, 140);
    test::fill_grid(grid, trunks);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uy(-4.0, 4.0), uz(0.6, 1.4);
    while (queries.size() < 40) {
      const Vec3 a(3.0, uy(rng), uz(rng)), b(9.0, uy(rng), uz(rng));
      if (!grid.is_occupied(a) && !grid.is_occupied(b)) queries.emplace_back(a, b);
    }
  }
};

Vec3List interior(const Vec3List& p) { return p.size() <= 2 ? Vec3List{} : Vec3List(p.begin() + 1, p.end() - 1); }
}  // namespace

// A work budget (BudgetClock::kWork) counts what a search costs: its
// set-up, its expansions and the first reading of every cell it meets
// (each expanded cell was read once at least). The first charges counted
// 2.2-3.0x less than the CPU the searches took, and A*-heavy plans overran
// their budgets by as much (docs/performance.md, "Work budgets").
TEST(AStar, AWorkBudgetCountsTheSearchTheExpansionsAndTheCellsRead) {
  const ForestQueries f;
  int searched = 0;
  for (const auto& [a, b] : f.queries) {
    for (const double clearance : {0.0, 0.3}) {
      AStarConfig cfg;
      cfg.clearance = clearance;
      AStar astar(cfg);
      WorkMeter meter;
      const CpuBudget budget(1e6, &meter, /*by_work=*/true);
      astar.set_budget(&budget);
      Vec3List path;
      const AStarStatus st = astar.search(f.grid, a, b, path);
      if (st != AStarStatus::kFound) continue;
      const int e = astar.last_expansions();
      ASSERT_GT(e, 0);
      double floor_units = kSearchUnits + e * kCellReadUnits + (e / 16) * 16 * kExpansionUnits;
      if (clearance > 0.0) floor_units += e * kClearanceReadUnits;
      EXPECT_GE(meter.units(), floor_units - 1e-9) << "clearance " << clearance << ", " << e << " expansions";
      ++searched;
    }
  }
  EXPECT_GT(searched, 40);
}

// The search box lies on the map's lattice: ends moved within their cells
// give the same way (only the exact ends differ).
TEST(AStar, TheWayDependsOnlyOnTheCellsOfItsEnds) {
  ForestQueries f;
  AStar astar;
  Vec3List p1, p2;
  int found = 0;
  for (const auto& [a, b] : f.queries) {
    // Both ends moved inside their cells (cells of 0.1 m from the corner).
    const Vec3 ca = ((a - f.grid.bounds().min()) / 0.1).array().floor().matrix() * 0.1 + f.grid.bounds().min();
    const Vec3 cb = ((b - f.grid.bounds().min()) / 0.1).array().floor().matrix() * 0.1 + f.grid.bounds().min();
    const Vec3 a2 = ca + Vec3(0.09, 0.01, 0.05), b2 = cb + Vec3(0.01, 0.08, 0.02);
    const Vec3 a1 = ca + Vec3(0.01, 0.09, 0.01), b1 = cb + Vec3(0.09, 0.02, 0.09);
    const AStarStatus s1 = astar.search(f.grid, a1, b1, p1);
    const AStarStatus s2 = astar.search(f.grid, a2, b2, p2);
    ASSERT_EQ(s1, s2);
    if (s1 != AStarStatus::kFound) continue;
    ++found;
    EXPECT_EQ(p1.front(), a1);
    EXPECT_EQ(p2.back(), b2);
    EXPECT_EQ(interior(p1), interior(p2));
  }
  EXPECT_GT(found, 30);
}

// The memo (on for LocalPlanner's searches) answers a repeat with the path a
// new search would find, and forgets when the search changes.
TEST(AStar, TheMemoAnswersARepeatAsANewSearchWould) {
  ForestQueries f;
  AStar fresh, memo;
  memo.set_memo(true);
  EXPECT_EQ(memo.memo_hits(), 0);
  Vec3List pf, pm;
  for (const auto& [a, b] : f.queries) ASSERT_EQ(memo.search(f.grid, a, b, pm), fresh.search(f.grid, a, b, pf));
  EXPECT_EQ(memo.memo_hits(), 0);
  // Repeats, with the ends moved a little (mostly within their cells).
  int hits_expected = 0;
  for (const auto& [a, b] : f.queries) {
    const Vec3 a2 = a + Vec3(0.004, -0.003, 0.002), b2 = b + Vec3(0.002, 0.004, 0.003);
    const auto cell = [&](const Vec3& x) {
      return Eigen::Vector3i(((x - f.grid.bounds().min()) / 0.1).array().floor().cast<int>());
    };
    if (cell(a2) == cell(a) && cell(b2) == cell(b)) ++hits_expected;
    const int before = memo.memo_hits();
    const AStarStatus sm = memo.search(f.grid, a2, b2, pm);
    const bool hit = memo.memo_hits() == before + 1;
    EXPECT_EQ(hit, cell(a2) == cell(a) && cell(b2) == cell(b));
    EXPECT_EQ(hit, memo.last_expansions() == 0);
    ASSERT_EQ(sm, fresh.search(f.grid, a2, b2, pf));
    EXPECT_EQ(pm, pf);
  }
  EXPECT_EQ(memo.memo_hits(), hits_expected);
  EXPECT_GT(hits_expected, 30);
  // Another altitude band is another search: forgotten.
  memo.set_altitude_band(0.5, 1.5);
  EXPECT_EQ(memo.memo_hits(), 0);
  fresh.set_altitude_band(0.5, 1.5);
  const auto& [a, b] = f.queries.front();
  ASSERT_EQ(memo.search(f.grid, a, b, pm), fresh.search(f.grid, a, b, pf));
  EXPECT_EQ(memo.memo_hits(), 0);
  EXPECT_EQ(pm, pf);
}

// One A* answers many searches from one buffer frame (and, with the memo on,
// with the map states its earlier searches cached): every answer is the one
// a new A* gives, in any order of searches, with or without a clearance,
// from starts inside the inflation, on the grid and behind the generic
// interface; and after the map changes and the memo is cleared, the answers
// follow the new map.
TEST(AStar, AnswersDoNotDependOnTheSearchesBefore) {
  ForestQueries f;
  const Forwarding generic(f.grid);
  std::mt19937 rng(17);
  // Ends across the whole map too (re-framing), and ends inside the inflation.
  auto queries = f.queries;
  std::uniform_real_distribution<double> ux(-1.0, 12.0), uy(-5.0, 5.0), uz(0.4, 1.6);
  while (queries.size() < 80) queries.emplace_back(Vec3(ux(rng), uy(rng), uz(rng)), Vec3(ux(rng), uy(rng), uz(rng)));
  std::shuffle(queries.begin(), queries.end(), rng);
  for (const double clearance : {0.0, 0.12})
    for (const bool memo : {false, true})
      for (const bool by_index : {true, false}) {
        AStarConfig c;
        c.clearance = clearance;
        c.margin = 1.5;
        AStar reused(c);
        reused.set_memo(memo);
        reused.reserve(300000);  // smaller than the largest boxes: those lose margin or fail alike
        const map::OccupancyMap& m = by_index ? static_cast<const map::OccupancyMap&>(f.grid) : generic;
        Vec3List pr, pf;
        int found = 0;
        for (const auto& [a, b] : queries) {
          AStar fresh(c);
          fresh.reserve(300000);
          const AStarStatus sr = reused.search(m, a, b, pr);
          ASSERT_EQ(sr, fresh.search(m, a, b, pf)) << "clearance " << clearance << " memo " << memo << " index " << by_index;
          ASSERT_EQ(pr, pf) << "clearance " << clearance << " memo " << memo << " index " << by_index;
          found += sr == AStarStatus::kFound;
        }
        EXPECT_GT(found, 40);
      }
  // The map changes: a wall at x = 6 across most of the queries' span, with
  // a gap. After clear_memo() the cached states are gone: the answers are
  // a new A*'s, and the ways keep out of the wall.
  AStar reused;
  reused.set_memo(true);
  Vec3List pr, pf;
  for (const auto& [a, b] : f.queries) reused.search(f.grid, a, b, pr);
  for (double y = -4.0; y <= 4.0; y += 0.05)
    if (std::abs(y - 1.0) > 0.6)
      for (double z = 0.0; z <= 3.0; z += 0.05) f.grid.set_occupied(Vec3(6.0, y, z));
  reused.clear_memo();
  int found = 0;
  for (const auto& [a, b] : f.queries) {
    AStar fresh;
    const AStarStatus sr = reused.search(f.grid, a, b, pr);
    ASSERT_EQ(sr, fresh.search(f.grid, a, b, pf));
    ASSERT_EQ(pr, pf);
    if (sr != AStarStatus::kFound) continue;
    ++found;
    for (const Vec3& x : interior(pr)) ASSERT_NE(f.grid.raw_state(x), map::CellState::kOccupied) << x.transpose();
  }
  EXPECT_GT(found, 10);
}

// reserve() makes the search buffers resident (16 bytes a cell), so that no
// search inside a plan's CPU budget pays for first-touch page faults.
TEST(AStar, ReservedBuffersAreResident) {
  auto resident = [] { return vcore_test::resident_bytes(); };
  if (resident() < 0) GTEST_SKIP() << "no /proc/self/statm";
  const long long before = resident();
  AStar astar;
  astar.reserve(1 << 20);  // 16 MiB of nodes
  EXPECT_GT(resident() - before, 15LL << 20);
}

// A VoxelGrid is read by index, with the clearance points taken as fixed
// neighbour cells; the generic interface reads it by coordinates. Same ways.
TEST(AStar, AVoxelGridReadByIndexGivesTheWaysOfTheGenericMap) {
  ForestQueries f;
  const Forwarding generic(f.grid);
  for (const double clearance : {0.0, 0.1, 0.12}) {
    AStarConfig c;
    c.clearance = clearance;
    AStar by_index(c), by_point(c);
    Vec3List pi, pp;
    int found = 0;
    for (const auto& [a, b] : f.queries) {
      const AStarStatus si = by_index.search(f.grid, a, b, pi);
      ASSERT_EQ(si, by_point.search(generic, a, b, pp)) << "clearance " << clearance;
      EXPECT_EQ(pi, pp) << "clearance " << clearance;
      found += si == AStarStatus::kFound;
      for (const Vec3& x : interior(pi)) EXPECT_FALSE(f.grid.is_occupied(x));
    }
    EXPECT_GT(found, 20) << "clearance " << clearance;
  }
}

namespace {
/// A wall across x = 2 (1.8 <= x < 2.4, -0.8 <= y <= 2.5, floor to the
/// top), everything else unknown, no inflation: a way past each end.
map::VoxelGrid wall_with_two_ends() {
  map::VoxelGridConfig gc;
  gc.bounds = Box3(Vec3(-1, -4, 0), Vec3(5, 4, 2));
  gc.resolution = 0.1;
  gc.inflation = 0.0;
  map::VoxelGrid map(gc);
  for (double x = 1.8; x < 2.4; x += 0.05)  // thicker than a search cell
    for (double y = -0.8; y <= 2.5; y += 0.05)
      for (double z = 0.0; z < 2.0; z += 0.05) map.set_occupied(Vec3(x, y, z));
  return map;
}
/// The searches round that wall: 0.2 m cells, optimal paths (the costs
/// decide, not the greedy order).
AStarConfig wall_search() {
  AStarConfig c;
  c.resolution = 0.2;
  c.margin = 4.0;
  c.max_expansions = 200000;
  c.heuristic_weight = 1.0;
  return c;
}
/// Where a path crosses the wall (its y there).
double y_at_wall(const Vec3List& path) {
  double y = 0.0;
  for (const Vec3& p : path)
    if (std::abs(p.x() - 2.1) < 0.2) y = p.y();
  return y;
}
/// Two trunks 0.7 m apart (surface to surface) on the line y = 0 at x = 2,
/// a 0.3 m inflation: a 0.1 m slot between them on the inflated map.
CylinderMap trunk_pair() {
  return CylinderMap({{2.0, 0.65, 0.3}, {2.0, -0.65, 0.3}}, Box3(Vec3(-1, -4, 0), Vec3(5, 4, 2)), 0.3);
}
AStarConfig slot_search() {
  AStarConfig c;
  c.resolution = 0.05;
  c.margin = 3.0;
  c.max_expansions = 400000;
  return c;
}
bool through_slot(const Vec3List& path) {
  for (const Vec3& p : path)
    if (std::abs(p.x() - 2.0) < 0.05 && std::abs(p.y()) < 0.3) return true;
  return false;
}
}  // namespace

// A wall across x = 2 with a gap at each end: the one past y = 2.5 through
// space the map has seen free, the one past y = -0.8 (nearer the straight line)
// through unknown space. unknown_cost picks the seen way; 1 the short one.
TEST(AStar, UnknownCostPrefersSpaceSeenFree) {
  map::VoxelGrid map = wall_with_two_ends();
  // Known free: a band from the start up to y = 3 and along it past the wall.
  for (double x = -1.0; x < 5.0; x += 0.05)
    for (double y = 2.6; y < 4.0; y += 0.05)
      for (double z = 0.0; z < 2.0; z += 0.05) map.set_free(Vec3(x, y, z));
  for (double y = 0.0; y < 4.0; y += 0.05)
    for (double x = -1.0; x < 1.8; x += 0.05)
      for (double z = 0.0; z < 2.0; z += 0.05) map.set_free(Vec3(x, y, z));
  AStarConfig c = wall_search();
  Vec3List path;
  AStar plain(c);
  ASSERT_EQ(plain.search(map, Vec3(0, 0.5, 1), Vec3(4, 0.5, 1), path), AStarStatus::kFound);
  EXPECT_LT(y_at_wall(path), -0.8) << "cost 1: the shorter way, through unknown space";
  c.unknown_cost = 3.0;
  AStar careful(c);
  ASSERT_EQ(careful.search(map, Vec3(0, 0.5, 1), Vec3(4, 0.5, 1), path), AStarStatus::kFound);
  EXPECT_GT(y_at_wall(path), 2.5) << "cost 3: round through the space seen free";
  for (const Vec3& x : path) EXPECT_FALSE(map.is_occupied(x)) << x.transpose();
}

// The wall of UnknownCostPrefersSpaceSeenFree, nothing seen free: at
// unknown cost 3 the way under the wall (y < -0.8) and the way over its
// far end (y > 2.5) are both through unknown space, the first the
// shorter. A neighbour's trail along the far way makes that one the
// cheaper (its cells at the cost of seen space); hints on occupied cells
// open nothing.
TEST(AStar, FreeHintsMakeAWayANeighbourFlewTheCheaper) {
  const map::VoxelGrid map = wall_with_two_ends();
  AStarConfig c = wall_search();
  c.unknown_cost = 3.0;
  const Vec3 a(0, 0.5, 1), b(4, 0.5, 1);
  Vec3List path;
  AStar astar(c);
  ASSERT_EQ(astar.search(map, a, b, path), AStarStatus::kFound);
  EXPECT_LT(y_at_wall(path), -0.8) << "no hints: the shorter way";
  // The trail: from the start past the far end (y = 2.7), on to the goal.
  // (The search's heuristic is scaled by the unknown cost: a trail is taken
  // where it is cheaper by that much, as here, 5.9 m against 3 x 5.1 m.)
  FreeHints trail(0.2);
  auto lay = [&](const Vec3& p, const Vec3& q) {
    for (double u = 0.0; u <= 1.0; u += 0.02) EXPECT_TRUE(trail.add(p + u * (q - p)));
  };
  lay(a, Vec3(2.1, 2.7, 1));
  lay(Vec3(2.1, 2.7, 1), b);
  astar.set_free_hints(&trail);
  ASSERT_EQ(astar.search(map, a, b, path), AStarStatus::kFound);
  EXPECT_GT(y_at_wall(path), 2.5) << "with the trail: the way the neighbour flew";
  for (const Vec3& x : path) EXPECT_FALSE(map.is_occupied(x)) << x.transpose();
  // A trail straight through the wall changes nothing about the wall.
  FreeHints through(0.2);
  for (double x = 0.0; x <= 4.0; x += 0.05) through.add(Vec3(x, 1.0, 1.0));
  astar.set_free_hints(&through);
  ASSERT_EQ(astar.search(map, a, b, path), AStarStatus::kFound);
  for (const Vec3& x : path) EXPECT_FALSE(map.is_occupied(x)) << x.transpose();
  astar.set_free_hints(nullptr);
  ASSERT_EQ(astar.search(map, a, b, path), AStarStatus::kFound);
  EXPECT_LT(y_at_wall(path), -0.8) << "hints removed: as before";
}

// The slot of ClearanceLeavesOutGapsTheInflationOnlyJustKeepsOpen: with a
// clearance the search goes round the pair, unless a neighbour has flown
// through the slot (hinted cells need no clearance); the inflation itself
// is kept either way.
TEST(AStar, AGapANeighbourFlewNeedsNoClearance) {
  const CylinderMap map = trunk_pair();
  AStarConfig c = slot_search();
  c.clearance = 0.15;
  Vec3List path;
  AStar astar(c);
  ASSERT_EQ(astar.search(map, Vec3(0, 0, 1), Vec3(4, 0, 1), path), AStarStatus::kFound);
  EXPECT_FALSE(through_slot(path));
  FreeHints trail(0.05);
  for (double x = 0.0; x <= 4.0; x += 0.01) trail.add(Vec3(x, 0.0, 1.0));
  astar.set_free_hints(&trail);
  ASSERT_EQ(astar.search(map, Vec3(0, 0, 1), Vec3(4, 0, 1), path), AStarStatus::kFound);
  EXPECT_TRUE(through_slot(path)) << "the neighbour flew the slot";
  for (const Vec3& p : path) EXPECT_FALSE(map.is_occupied(p)) << p.transpose();
}

TEST(FreeHints, CellsCapacityAndBadInput) {
  FreeHints h(0.2, 3);
  EXPECT_EQ(h.size(), 0u);
  EXPECT_FALSE(h.contains(Vec3(0.1, 0.1, 0.1)));
  EXPECT_TRUE(h.add(Vec3(0.1, 0.1, 0.1)));
  EXPECT_TRUE(h.contains(Vec3(0.19, 0.01, 0.15)));  // the same cell
  EXPECT_FALSE(h.contains(Vec3(0.21, 0.1, 0.1)));   // the next one
  EXPECT_FALSE(h.contains(Vec3(-0.1, 0.1, 0.1)));   // across zero: floor, not truncation
  EXPECT_TRUE(h.add(Vec3(-0.1, 0.1, 0.1)));
  EXPECT_TRUE(h.contains(Vec3(-0.01, 0.1, 0.1)));
  EXPECT_TRUE(h.add(Vec3(0.1, 0.1, 0.1)));  // already there: no room needed
  EXPECT_TRUE(h.add(Vec3(5, 5, 5)));
  EXPECT_EQ(h.size(), 3u);
  EXPECT_FALSE(h.add(Vec3(7, 7, 7))) << "full";
  EXPECT_FALSE(h.contains(Vec3(7, 7, 7)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(h.add(Vec3(nan, 0, 0)));  // ignored
  EXPECT_FALSE(h.contains(Vec3(nan, 0, 0)));
  EXPECT_FALSE(h.contains(Vec3(1e300, 0, 0)));
  h.clear();
  EXPECT_EQ(h.size(), 0u);
  // Sources: cells of a source left out do not count, and come back.
  FreeHints by(0.2);
  EXPECT_TRUE(by.add(Vec3(1, 1, 1), 2));
  EXPECT_TRUE(by.add(Vec3(3, 3, 3), 5));
  EXPECT_TRUE(by.add(Vec3(3, 3, 3), 2));
  EXPECT_TRUE(by.add(Vec3(7, 7, 7), 70));  // 63 and up share a bit
  by.set_active(~FreeHints::bit(2));
  EXPECT_FALSE(by.contains(Vec3(1, 1, 1)));
  EXPECT_TRUE(by.contains(Vec3(3, 3, 3))) << "source 5 as well";
  EXPECT_TRUE(by.contains(Vec3(7, 7, 7)));
  by.set_active(~FreeHints::bit(64));
  EXPECT_FALSE(by.contains(Vec3(7, 7, 7)));
  EXPECT_EQ(FreeHints::bit(63), FreeHints::bit(100));
  by.set_active(~std::uint64_t{0});
  EXPECT_TRUE(by.contains(Vec3(1, 1, 1)));
  EXPECT_EQ(by.size(), 3u);
  EXPECT_THROW(FreeHints{0.0}, ConfigError);
  EXPECT_THROW(FreeHints{nan}, ConfigError);
  EXPECT_THROW((FreeHints{0.2, 0}), ConfigError);
}

// Trails of several sources added interleaved (as the agent records its
// neighbours, one point each in turn), with repeats of each source's last
// cell, after a clear() and past the capacity: each source's cells are
// exactly those a plain set per source holds.
TEST(FreeHints, InterleavedSourcesKeepEachSourcesCells) {
  constexpr int kSources = 5;
  FreeHints h(0.2, 400);
  std::vector<std::set<std::tuple<int, int, int>>> ref(kSources);
  std::set<std::tuple<int, int, int>> all;
  auto cell = [](const Vec3& p) {
    return std::make_tuple(int(std::floor(p.x() / 0.2)), int(std::floor(p.y() / 0.2)), int(std::floor(p.z() / 0.2)));
  };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> step(-0.08, 0.12);
  for (int round = 0; round < 2; ++round) {
    std::vector<Vec3> at(kSources);
    for (int j = 0; j < kSources; ++j) at[j] = Vec3(0.3 * j, 0.0, 1.0);
    for (int k = 0; k < 300; ++k)
      for (int j = 0; j < kSources; ++j) {
        at[j] += Vec3(step(rng), 0.5 * step(rng), 0.2 * step(rng));
        const auto c = cell(at[j]);
        const bool room = all.count(c) > 0 || all.size() < 400;
        EXPECT_EQ(h.add(at[j], j), room) << "round " << round << ", point " << k << ", source " << j;
        if (room) {
          all.insert(c);
          ref[static_cast<std::size_t>(j)].insert(c);
        }
      }
    EXPECT_EQ(h.size(), all.size());
    for (int j = 0; j < kSources; ++j) {
      h.set_active(FreeHints::bit(j));
      for (const auto& c : all) {
        const Vec3 centre = 0.2 * Vec3(std::get<0>(c) + 0.5, std::get<1>(c) + 0.5, std::get<2>(c) + 0.5);
        EXPECT_EQ(h.contains(centre), ref[static_cast<std::size_t>(j)].count(c) > 0) << "source " << j;
      }
    }
    h.set_active(~std::uint64_t{0});
    h.clear();
    for (auto& r : ref) r.clear();
    all.clear();
  }
}

// Many cells: the table grows several times (it starts at 1024 slots and
// is kept at most half full), every cell added is found with its sources
// after each growth, cells never added are not, the capacity still
// refuses the cell past it, and clear() empties the grown table.
TEST(FreeHints, GrowingTableKeepsEveryCell) {
  constexpr int kCells = 6000;
  FreeHints h(0.2, kCells);
  auto at = [](int i) {  // distinct cells on a 3-D lattice, centres
    return Vec3(0.2 * (i % 37) + 0.1, 0.2 * ((i / 37) % 41) - 3.9, 0.2 * (i / (37 * 41)) + 0.1);
  };
  for (int i = 0; i < kCells; ++i) {
    ASSERT_TRUE(h.add(at(i), i % 3));
    if (i == 511 || i == 1023 || i == 2047 || i == 4095) {  // around each growth
      for (int k = 0; k <= i; ++k) ASSERT_TRUE(h.contains(at(k))) << "cell " << k << " after " << i + 1;
    }
  }
  EXPECT_EQ(h.size(), static_cast<std::size_t>(kCells));
  for (int i = 0; i < kCells; ++i) ASSERT_TRUE(h.contains(at(i))) << i;
  for (int i = kCells; i < kCells + 500; ++i) EXPECT_FALSE(h.contains(at(i))) << i;
  EXPECT_FALSE(h.add(at(kCells), 0)) << "past the capacity";
  EXPECT_TRUE(h.add(at(6), 1)) << "a cell already there needs no room";
  // Sources survive the growths: cell i was added by source i % 3.
  h.set_active(FreeHints::bit(1));
  for (int i = 0; i < 300; ++i) EXPECT_EQ(h.contains(at(i)), i % 3 == 1 || i == 6) << i;
  h.set_active(~std::uint64_t{0});
  h.clear();
  EXPECT_EQ(h.size(), 0u);
  for (int i = 0; i < kCells; i += 97) EXPECT_FALSE(h.contains(at(i)));
  EXPECT_TRUE(h.add(at(5)));
  EXPECT_TRUE(h.contains(at(5)));
  EXPECT_EQ(h.size(), 1u);
}

// A low bar across the way (z < 1.2) that ends at y = +-1: over it is
// shorter, round it is level. vertical_cost 3 goes round.
TEST(AStar, VerticalCostPrefersGoingRound) {
  map::VoxelGridConfig gc;
  gc.bounds = Box3(Vec3(-1, -3, 0), Vec3(5, 3, 3));
  gc.resolution = 0.1;
  map::VoxelGrid map(gc);
  map.fill(map::CellState::kFree);
  for (double y = -1.0; y <= 1.0; y += 0.05)
    for (double z = 0.0; z < 1.2; z += 0.05) map.set_occupied(Vec3(2.0, y, z));
  AStarConfig c;
  c.resolution = 0.1;
  c.margin = 2.0;
  c.heuristic_weight = 1.0;
  auto max_z = [](const Vec3List& path) {
    double z = 0.0;
    for (const Vec3& p : path) z = std::max(z, p.z());
    return z;
  };
  Vec3List path;
  AStar plain(c);
  ASSERT_EQ(plain.search(map, Vec3(0, 0, 0.8), Vec3(4, 0, 0.8), path), AStarStatus::kFound);
  EXPECT_GT(max_z(path), 1.15) << "cost 1: over the bar";
  c.vertical_cost = 3.0;
  AStar level(c);
  ASSERT_EQ(level.search(map, Vec3(0, 0, 0.8), Vec3(4, 0, 0.8), path), AStarStatus::kFound);
  EXPECT_LT(max_z(path), 1.0) << "cost 3: round the bar's end";
  AStarConfig bad;
  bad.unknown_cost = 0.5;
  EXPECT_THROW(AStar{bad}, ConfigError);
  bad.unknown_cost = 1.0;
  bad.vertical_cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(AStar{bad}, ConfigError);
}

// Two trunks 0.7 m apart (surface to surface) on the straight line, more
// trunks round them: the inflated map (0.3 m) keeps a 0.1 m slot between
// the pair. With clearance 0 the search takes the slot; with 0.15 m it goes
// round the pair, every point keeping the clearance.
TEST(AStar, ClearanceLeavesOutGapsTheInflationOnlyJustKeepsOpen) {
  const double r = 0.3;
  const CylinderMap map = trunk_pair();
  AStarConfig c = slot_search();
  Vec3List path;
  AStar plain(c);
  ASSERT_EQ(plain.search(map, Vec3(0, 0, 1), Vec3(4, 0, 1), path), AStarStatus::kFound);
  EXPECT_TRUE(through_slot(path)) << "clearance 0: through the slot";
  c.clearance = 0.15;
  AStar wide(c);
  ASSERT_EQ(wide.search(map, Vec3(0, 0, 1), Vec3(4, 0, 1), path), AStarStatus::kFound);
  EXPECT_FALSE(through_slot(path)) << "clearance 0.15: round the pair";
  for (std::size_t k = 1; k + 1 < path.size(); ++k) {
    const Vec3& p = path[k];
    for (double y0 : {0.65, -0.65})
      EXPECT_GT(std::hypot(p.x() - 2.0, p.y() - y0), r + 0.3 + 0.15 - 0.05) << p.transpose();
  }
  AStarConfig bad;
  bad.clearance = -0.1;
  EXPECT_THROW(AStar{bad}, ConfigError);
  bad.clearance = std::numeric_limits<double>::infinity();
  EXPECT_THROW(AStar{bad}, ConfigError);
}

// A wide gap on the straight line, another far to the side: a column
// avoided over the first sends the search through the second, at every
// height; an altitude band keeps every cell of the path inside it.
TEST(AStar, AvoidedColumnsAndTheAltitudeBandAreKeptOutOf) {
  std::vector<test::Cylinder> wall;
  for (double y = -3.0; y <= 3.0; y += 0.3)
    if (std::abs(y) > 0.5 && std::abs(y - 2.4) > 0.3) wall.push_back({2.0, y, 0.12});
  CylinderMap map(wall, Box3(Vec3(-1, -4, 0), Vec3(5, 4, 3)), 0.1);
  AStarConfig c;
  c.resolution = 0.1;
  c.margin = 3.0;
  c.max_expansions = 400000;
  auto crossing_y = [](const Vec3List& path) {
    for (const Vec3& p : path)
      if (std::abs(p.x() - 2.0) < 0.06) return p.y();
    return std::numeric_limits<double>::quiet_NaN();
  };
  AStar astar(c);
  Vec3List path;
  ASSERT_EQ(astar.search(map, Vec3(0, 0, 1.5), Vec3(4, 0, 1.5), path), AStarStatus::kFound);
  EXPECT_LT(std::abs(crossing_y(path)), 0.5) << "the straight gap";
  const std::vector<AStar::Avoid> avoid{{Vec3(2.0, 0.0, 1.5), 0.6}};
  astar.set_avoid(&avoid);
  ASSERT_EQ(astar.search(map, Vec3(0, 0, 1.5), Vec3(4, 0, 1.5), path), AStarStatus::kFound);
  EXPECT_NEAR(crossing_y(path), 2.4, 0.3) << "the gap to the side";
  for (const Vec3& p : path) EXPECT_GT((p - avoid[0].center).head<2>().norm(), 0.6 - 1e-9) << p.transpose();
  // A ball-high region only: over or under it is allowed again.
  const std::vector<AStar::Avoid> low{{Vec3(2.0, 0.0, 0.5), 0.6, 0.5}};
  astar.set_avoid(&low);
  ASSERT_EQ(astar.search(map, Vec3(0, 0, 1.5), Vec3(4, 0, 1.5), path), AStarStatus::kFound);
  EXPECT_LT(std::abs(crossing_y(path)), 0.5);
  astar.set_avoid(nullptr);
  // The band: a wall whose way on the straight line is a hole near the
  // floor; between 1.2 and 1.8 m the search goes round the wall's end.
  {
    map::VoxelGridConfig gc;
    gc.bounds = Box3(Vec3(-1, -4, 0), Vec3(5, 4, 3));
    gc.resolution = 0.1;
    map::VoxelGrid low_hole(gc);
    low_hole.fill(map::CellState::kFree);
    for (double y = -2.0; y <= 2.0; y += 0.05)
      for (double z = 0.0; z < 3.0; z += 0.05)
        if (!(std::abs(y) < 0.6 && z < 0.8)) low_hole.set_occupied(Vec3(2.0, y, z));
    AStar plain(c);
    ASSERT_EQ(plain.search(low_hole, Vec3(0, 0, 1.5), Vec3(4, 0, 1.5), path), AStarStatus::kFound);
    double z_min = 3.0;
    for (const Vec3& p : path) z_min = std::min(z_min, p.z());
    EXPECT_LT(z_min, 0.8) << "no band: through the hole";
    plain.set_altitude_band(1.2, 1.8);
    ASSERT_EQ(plain.search(low_hole, Vec3(0, 0, 1.5), Vec3(4, 0, 1.5), path), AStarStatus::kFound);
    for (const Vec3& p : path) {
      EXPECT_GE(p.z(), 1.2 - 1e-9);
      EXPECT_LE(p.z(), 1.8 + 1e-9);
    }
  }
  // Closing every gap leaves no path.
  const std::vector<AStar::Avoid> all{{Vec3(2.0, 0.0, 1.5), 0.6}, {Vec3(2.0, 2.4, 1.5), 0.6}};
  astar.set_avoid(&all);
  EXPECT_EQ(astar.search(map, Vec3(0, 0, 1.5), Vec3(4, 0, 1.5), path), AStarStatus::kNoPath);
}

// A start inside the inflation at the mouth of a slot the inflated map has
// closed (two trunks 0.55 m apart): the nearest free cells lie on both
// sides, but the way out is back, a few cm, not 0.3 m through the slot.
// The path leaves backward and goes round the pair.
TEST(AStar, StartInsideTheInflationLeavesByTheShortestWayOut) {
  const double r = 0.3;
  CylinderMap map({{2.0, 0.575, r}, {2.0, -0.575, r}}, Box3(Vec3(-1, -4, 0), Vec3(5, 4, 2)), 0.3);
  const Vec3 start(1.86, 0.0, 1.0);  // just inside the inflation of both, in front of the slot
  ASSERT_TRUE(map.is_occupied(start));
  ASSERT_FALSE(map.raw_state(start) == map::CellState::kOccupied);
  AStarConfig c;
  c.resolution = 0.05;
  c.margin = 3.0;
  c.max_expansions = 400000;
  // Also with a clearance (the start then lies 0.15 m deeper in the blocked
  // region: before, such a start was refused as blocked).
  for (double clearance : {0.0, 0.15}) {
    SCOPED_TRACE(clearance);
    c.clearance = clearance;
    AStar astar(c);
    Vec3List path;
    ASSERT_EQ(astar.search(map, start, Vec3(4, 0, 1), path), AStarStatus::kFound);
    // No point of the path in the slot between the trunks.
    for (const Vec3& p : path) EXPECT_FALSE(std::abs(p.x() - 2.0) < 0.1 && std::abs(p.y()) < 0.3) << p.transpose();
    // The first free point of the path is near the start, behind it.
    std::size_t k = 0;
    while (k < path.size() && map.is_occupied(path[k])) ++k;
    ASSERT_LT(k, path.size());
    EXPECT_LT((path[k] - start).norm(), 0.25) << path[k].transpose();
    EXPECT_LT(path[k].x(), start.x() + 0.05);
    // From then on the path stays free.
    for (std::size_t j = k; j < path.size(); ++j) EXPECT_FALSE(map.is_occupied(path[j])) << path[j].transpose();
  }
}

namespace {
spline::UniformBSpline line(const Vec3& from, const Vec3& vel, double t0, int n = 10) {
  ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = from + (i - 1.0) * vel;  // |vel| m per knot span of 1 s
  return spline::UniformBSpline(q, 3, 1.0, t0);
}
}  // namespace

TEST(FirstConflict, FindsTheFirstCloseApproachAndWho) {
  // Drone along +x at y = 0; neighbour 7 along -x at y = 0.3 (head-on, they meet at x = 3 at t = 3).
  const auto self = line(Vec3(0, 0, 1), Vec3(1, 0, 0), 0.0);
  std::vector<Neighbour> nb{{4, line(Vec3(0, 5, 1), Vec3(1, 0, 0), 0.0)},  // parallel, 5 m away
                            {7, line(Vec3(6, 0.3, 1), Vec3(-1, 0, 0), 0.0)}};
  const auto c = first_conflict(self, nb, 0.0, 6.0, 0.01, 0.6);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->neighbour, 7);
  EXPECT_LT(c->distance, 0.6);
  // Closing at 2 m/s with 0.3 m lateral offset: distance 0.6 when |dx| = 0.52, at t = 3 - 0.26.
  EXPECT_NEAR(c->time, 3.0 - std::sqrt(0.6 * 0.6 - 0.09) / 2.0, 0.02);
  // Outside the window, or with a smaller distance than the lateral offset: none.
  EXPECT_FALSE(first_conflict(self, nb, 0.0, 2.5, 0.01, 0.6).has_value());
  EXPECT_FALSE(first_conflict(self, nb, 0.0, 6.0, 0.01, 0.25).has_value());
  EXPECT_FALSE(first_conflict(self, {}, 0.0, 6.0, 0.01, 0.6).has_value());
}

// The check skips neighbours whose control-point boxes stay out of reach
// (per half-second window): the answer must be the one of evaluating every
// neighbour at every sample, the definition written out here.
TEST(FirstConflict, GivesTheAnswerOfCheckingEveryNeighbourAtEverySample) {
  std::mt19937 rng(20261217);  // printed on failure through the trial number
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_spline = [&](double spread) {
    const int n = 4 + static_cast<int>(std::abs(u(rng)) * 12);
    ControlPoints q(3, n);
    Vec3 x(spread * u(rng), spread * u(rng), 1.0 + 0.5 * u(rng));
    const Vec3 v(u(rng), u(rng), 0.2 * u(rng));
    for (int i = 0; i < n; ++i) {
      x += v + 0.3 * Vec3(u(rng), u(rng), 0.1 * u(rng));
      q.col(i) = x;
    }
    return spline::UniformBSpline(q, 3, 0.3 + 0.4 * std::abs(u(rng)), 2.0 * u(rng));
  };
  int conflicts = 0, clear = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const auto self = random_spline(1.0);
    std::vector<Neighbour> nbs;
    const int m = static_cast<int>(std::abs(u(rng)) * 30);
    for (int k = 0; k < m; ++k)
      nbs.push_back({static_cast<DroneId>(k), random_spline(4.0 + 4.0 * std::abs(u(rng))), 0.3 * std::abs(u(rng))});
    const double t0 = self.start_time() + u(rng), t1 = t0 + 4.0 * std::abs(u(rng));
    const double dmin = 0.2 + 0.8 * std::abs(u(rng));
    for (const ConflictRule rule : {ConflictRule::kStrict, ConflictRule::kNoCloserThanAtStart}) {
      const auto a = first_conflict(self, nbs, t0, t1, 0.05, dmin, rule);
      const auto b = test::first_conflict_by_definition(self, nbs, t0, t1, 0.05, dmin, rule);
      ASSERT_EQ(a.has_value(), b.has_value()) << "trial " << trial << " rule " << int(rule);
      if (!a) {
        ++clear;
        continue;
      }
      ++conflicts;
      EXPECT_EQ(a->time, b->time) << "trial " << trial << " rule " << int(rule);
      EXPECT_EQ(a->neighbour, b->neighbour) << "trial " << trial << " rule " << int(rule);
      EXPECT_NEAR(a->distance, b->distance, 1e-12) << "trial " << trial << " rule " << int(rule);
    }
  }
  // Both kinds of answer were asked for.
  EXPECT_GT(conflicts, 80);
  EXPECT_GT(clear, 80);
}

// Two drones closer than the limit: by the relaxed rule a trajectory that
// separates them (or keeps the distance) is no conflict, one that closes in
// still is; by the strict rule both are.
TEST(FirstConflict, TooCloseAtTheStartMayOnlySeparate) {
  std::vector<Neighbour> nb{{3, line(Vec3(0, 0.45, 1), Vec3(0, 0, 0), 0.0)}};  // hovering 0.45 m away
  const auto away = line(Vec3(0, 0, 1), Vec3(0, -0.5, 0), 0.0);
  const auto along = line(Vec3(0, 0, 1), Vec3(0.0, 0.0, 0), 0.0);
  const auto closer = line(Vec3(0, 0, 1), Vec3(0, 0.2, 0), 0.0);
  for (const auto* t : {&away, &along, &closer})
    EXPECT_TRUE(first_conflict(*t, nb, 0.0, 1.5, 0.05, 0.5).has_value());
  EXPECT_FALSE(first_conflict(away, nb, 0.0, 1.5, 0.05, 0.5, ConflictRule::kNoCloserThanAtStart).has_value());
  EXPECT_FALSE(first_conflict(along, nb, 0.0, 1.5, 0.05, 0.5, ConflictRule::kNoCloserThanAtStart).has_value());
  const auto c = first_conflict(closer, nb, 0.0, 1.5, 0.05, 0.5, ConflictRule::kNoCloserThanAtStart);
  ASSERT_TRUE(c.has_value());
  EXPECT_LT(c->distance, 0.449);
  // A neighbour that was far at the start keeps the full limit.
  std::vector<Neighbour> far{{4, line(Vec3(0, -1.2, 1), Vec3(0, 0, 0), 0.0)}};
  EXPECT_TRUE(first_conflict(away, far, 0.0, 1.5, 0.05, 0.5, ConflictRule::kNoCloserThanAtStart).has_value());
}

TEST(FirstConflict, AFinishedNeighbourHoversAtItsEnd) {
  const auto self = line(Vec3(0, 0, 1), Vec3(1, 0, 0), 10.0);
  // The neighbour's trajectory ended at t = 3 at (x = 5.x); we reach it later.
  std::vector<Neighbour> nb{{1, line(Vec3(-2, 0, 1), Vec3(1, 0, 0), -5.0)}};
  const Vec3 end = nb[0].trajectory.position(nb[0].trajectory.end_time());
  const auto c = first_conflict(self, nb, 10.0, self.end_time(), 0.01, 0.5);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR((self.position(c->time) - end).norm(), 0.5, 0.02);
}

// opt::edge_exit_time: a wall whose raw cells end at x = 5.1 (0.3 m
// inflation: cells with centres up to 5.35 blocked). A curve from a free
// start on the band's edge, x = 5.45, into the band and out again gives
// the time it is free again; a line that meets a raw cell, one still in the
// band after `leave_within` metres, or one that never enters it gives
// -infinity.
TEST(EdgeExitTime, TheBandIsLeftWithinTheLeaveDistanceOnRawFreeCells) {
  map::VoxelGrid m = free_corridor_grid();
  for (double y = -3.0; y < 3.0; y += 0.1)
    for (double z = 0.05; z < 3.0; z += 0.1) m.set_occupied(Vec3(5.05, y, z));  // x in [5.0, 5.1)
  auto line = [](const Vec3& a, const Vec3& b) {
    ControlPoints q(3, 4);
    q.col(0) = q.col(1) = a;
    q.col(2) = q.col(3) = b;
    return spline::UniformBSpline(q, 3, 1.0, 0.0);  // from a at t = 0 to b at t = 1
  };
  ASSERT_FALSE(m.is_occupied(Vec3(5.45, 0, 1)));
  ASSERT_TRUE(m.is_occupied(Vec3(5.35, 0, 1)));
  // From the band's edge into it and out again along x.
  ControlPoints q(3, 6);
  q.col(0) = q.col(1) = Vec3(5.45, 0, 1);
  q.col(2) = Vec3(5.2, 0, 1);
  q.col(3) = Vec3(5.6, 0, 1);
  q.col(4) = q.col(5) = Vec3(5.8, 0, 1);
  const spline::UniformBSpline out(q, 3, 0.5, 0.0);
  const double t_out = edge_exit_time(out, m, 0.5);
  ASSERT_TRUE(std::isfinite(t_out)) << "the exit is not found";
  EXPECT_FALSE(m.is_occupied(out.position(t_out)));
  EXPECT_TRUE(m.is_occupied(out.position(t_out - 0.05)));
  bool in_band = false;
  for (double t = 0.0; t < t_out; t += 0.01) in_band = in_band || m.is_occupied(out.position(t));
  EXPECT_TRUE(in_band);
  // The same exit with a leave distance shorter than the way through the band.
  EXPECT_EQ(edge_exit_time(out, m, 0.05), -std::numeric_limits<double>::infinity());
  // Through the wall: a raw cell.
  EXPECT_EQ(edge_exit_time(line(Vec3(5.45, 0, 1), Vec3(4.5, 0, 1)), m, 5.0), -std::numeric_limits<double>::infinity());
  // Away from the wall: never in the band.
  EXPECT_EQ(edge_exit_time(line(Vec3(5.45, 0, 1), Vec3(7.0, 0, 1)), m, 5.0), -std::numeric_limits<double>::infinity());
}
