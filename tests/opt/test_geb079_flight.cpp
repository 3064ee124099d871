// Proof on a real map: OctoMap's public scan of a university
// floor (geb079.bt, 8 cm cells), loaded through the OctoMap adapter. One
// drone flies the corridor along y = 0 at z = 1 from one end to the other,
// replanning every 1 s on a 7.5 m horizon; every flown sample is checked
// against the map's occupied cells inflated by the body radius (0.2 m).
#include <gtest/gtest.h>

#include "forest.hpp"
#include "vcore/map/octomap_map.hpp"
#include "vcore/opt.hpp"

using namespace vcore;
using namespace vcore::opt;

TEST(Geb079Flight, FliesTheCorridorEndToEndCollisionFree) {
  const std::string path = std::string(VCORE_DATA_DIR) + "/geb079.bt";
  // Planning map: inflation 0.3 (body 0.2 + 0.1 margin); truth: body radius.
  const map::OctoMapMap plan_map = map::OctoMapMap::load(path, 0.3);
  const map::OctoMapMap truth(plan_map.tree_ptr(), 0.2);
  test::FlightConfig fc;
  fc.start = Vec3(-5.5, 0.0, 1.0);
  fc.goal = Vec3(29.0, 0.0, 1.0);
  fc.truth = &truth;
  fc.time_limit = 60.0;
  ASSERT_FALSE(plan_map.is_occupied(fc.start));
  ASSERT_FALSE(plan_map.is_occupied(fc.goal));
  PlannerConfig pc;
  pc.time_budget_ms = 20.0;  // outcome independent of this machine's speed
  pc.astar.unknown_is_free = true;  // unobserved cells in the corridor
  LocalPlanner planner(pc);
  const test::FlightOutcome o = test::fly({}, plan_map, planner, fc);
  const std::string info = o.problem + " | plans " + std::to_string(o.plans) + " failed " +
                           std::to_string(o.failed_plans) + " time " + std::to_string(o.time);
  EXPECT_TRUE(o.reached) << info;
  EXPECT_FALSE(o.collided) << info;
  EXPECT_FALSE(o.ran_off) << info;
  EXPECT_LE(o.max_vel, 2.0 * 1.05) << info;
  EXPECT_LE(o.max_acc, 3.0 * 1.05) << info;
}
