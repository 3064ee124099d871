// Proof on one drone: 30 seeded E3 forests, map fully known
// (VoxelGrid, inflation 0.3 = body 0.2 + 0.1 margin), one drone from
// (0, 0, 1) to (36, 0, 1) at 2 m/s, a_max 3, horizon 7.5 m, replanning every
// 1 s (or on a collision of the current trajectory), executing perfectly.
// Every executed piece is checked densely against the TRUE cylinders.
#include <gtest/gtest.h>

#include <algorithm>

#include "forest.hpp"
#include "vcore/opt.hpp"

using namespace vcore;
using namespace vcore::opt;

namespace {
class ForestFlight : public ::testing::TestWithParam<unsigned> {};
}  // namespace

TEST_P(ForestFlight, ReachesTheGoalCollisionFreeWithinLimits) {
  const unsigned seed = GetParam();
  test::FlightConfig fc;
  const auto trunks = test::make_forest(seed, {fc.start, fc.goal});
  ASSERT_GE(trunks.size(), 60u) << "seed " << seed;
  map::VoxelGrid grid(test::forest_grid_config());
  test::fill_grid(grid, trunks);
  // Paper defaults (2 m/s, 3 m/s^2, horizon 7.5 m); a generous budget so
  // that the outcome does not depend on this machine's speed (the budget
  // itself is tested in test_local_planner.cpp).
  PlannerConfig pc;
  pc.time_budget_ms = 20.0;
  LocalPlanner planner(pc);
  const test::FlightOutcome o = test::fly(trunks, grid, planner, fc);
  std::vector<double> ms = o.plan_ms;
  std::sort(ms.begin(), ms.end());
  const std::string info = "seed " + std::to_string(seed) + ": " + o.problem + " | plans " +
                           std::to_string(o.plans) + " failed " + std::to_string(o.failed_plans) + " approx " +
                           std::to_string(o.approximate_plans) + " min clearance " +
                           std::to_string(o.min_clearance) + " time " + std::to_string(o.time);
  EXPECT_TRUE(o.reached) << info;
  EXPECT_FALSE(o.collided) << info;
  EXPECT_FALSE(o.ran_off) << info;
  EXPECT_GT(o.min_clearance, fc.body_radius) << info;
  EXPECT_LE(o.max_vel, 2.0 * 1.05) << info;
  EXPECT_LE(o.max_acc, 3.0 * 1.05) << info;
  RecordProperty("plans", o.plans);
  RecordProperty("flight_time_s", std::to_string(o.time));
  RecordProperty("median_plan_ms", ms.empty() ? "0" : std::to_string(ms[ms.size() / 2]));
}

INSTANTIATE_TEST_SUITE_P(Seeds, ForestFlight, ::testing::Range(1u, 31u));

// The checker can fail: without the obstacle term the same flights hit
// trunks or never get a safe plan.
TEST(ForestFlightControl, WithoutObstacleCostTheFlightFails) {
  int bad = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    test::FlightConfig fc;
    fc.time_limit = 25.0;
    const auto trunks = test::make_forest(seed, {fc.start, fc.goal});
    map::VoxelGrid grid(test::forest_grid_config());
    test::fill_grid(grid, trunks);
    PlannerConfig pc;
    pc.lambda_c = 0.0;
    pc.max_rebounds = 0;
    pc.max_weight_raises = 0;
    pc.topology.max_detours = 0;  // detour guesses alone find ways round a sparse forest
    pc.retry_with_astar_guess = false;
    LocalPlanner planner(pc);
    const test::FlightOutcome o = test::fly(trunks, grid, planner, fc);
    bad += (!o.reached || o.collided) ? 1 : 0;
  }
  EXPECT_EQ(bad, 3);
}

// Forests three times as dense as E3 (200 trunks, gaps down to 0.8 m
// between trunk surfaces, 0.2 m between inflated ones): every flight
// reaches the goal without a collision, on plans bounded by the budget.
namespace {
/// One drone through a 200-trunk forest of `seed`, planner `pc`.
test::FlightOutcome fly_dense(unsigned seed, PlannerConfig pc, double time_limit) {
  test::FlightConfig fc;
  fc.time_limit = time_limit;
  const auto trunks = test::make_forest(seed, {fc.start, fc.goal}, 200);
  map::VoxelGrid grid(test::forest_grid_config());
  test::fill_grid(grid, trunks);
  pc.time_budget_ms = 20.0;  // machine-independent outcome (see ForestFlight)
  LocalPlanner planner(pc);
  return test::fly(trunks, grid, planner, fc);
}
}  // namespace

class DenseForestFlight : public ::testing::TestWithParam<unsigned> {};

TEST_P(DenseForestFlight, ReachesTheGoalCollisionFreeInBoundedTime) {
  const unsigned seed = GetParam();
  const PlannerConfig pc;
  const test::FlightOutcome o = fly_dense(seed, pc, 60.0);
  const std::string info = o.problem + " | plans " + std::to_string(o.plans) + " failed " +
                           std::to_string(o.failed_plans);
  EXPECT_TRUE(o.reached) << "seed " << seed << ": " << info;
  EXPECT_FALSE(o.collided) << "seed " << seed << ": " << info;
  EXPECT_LE(o.max_vel, pc.max_vel * 1.05) << info;
}

INSTANTIATE_TEST_SUITE_P(Seeds, DenseForestFlight, ::testing::Range(1u, 11u));

// The control: without the topology front end (detours and the A* guess)
// the same dense forests stop the drone on some seeds.
TEST(DenseForestFlightControl, WithoutOtherTopologiesSomeFlightsFail) {
  PlannerConfig pc;
  pc.topology.max_detours = 0;
  pc.retry_with_astar_guess = false;
  int bad = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const test::FlightOutcome o = fly_dense(seed, pc, 40.0);
    bad += (!o.reached || o.collided) ? 1 : 0;
  }
  EXPECT_GE(bad, 2);
}
