// vcore::sim::Simulation: a trial driven step by step gives the same record
// as run_trial, exposes every drone's state, agent and map between steps,
// and refuses what it cannot answer.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "vcore/core/error.hpp"
#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/simulation.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {

// Four drones past a few trunks. A generous replan budget: every plan runs
// to its end, so two runs of the same trial are identical (a budget that
// ends plans depends on the machine's timing).
Scenario small_forest() {
  return parse_scenario(R"(name: sim-steps
seed: 3
time_limit: 40
world:
  bounds: {min: [-3, -8, 0], max: [20, 8, 3]}
  obstacles:
    - {type: cylinder, center: [4.5, -1.5], radius: 0.4, height: 3}
    - {type: cylinder, center: [5.5, 1.5], radius: 0.4, height: 3}
swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [14, 0, 0]
  max_speed: 1.5
planner:
  time_budget_ms: 1000
)",
                        "sim-steps.yaml");
}

}  // namespace

TEST(Simulation, SteppedToTheEndIsRunTrial) {
  const Scenario sc = small_forest();
  Simulation sim(sc, 0);
  EXPECT_EQ(sim.size(), 4);
  EXPECT_DOUBLE_EQ(sim.time(), 0.0);
  long steps = 0;
  while (sim.step()) {
    ++steps;
    EXPECT_NEAR(sim.time(), steps * sc.sim.dt, 1e-9);
  }
  EXPECT_TRUE(sim.done());
  EXPECT_FALSE(sim.step()) << "a finished trial does not step again";
  const TrialMetrics a = compute_metrics(sim.finish());
  const TrialMetrics b = compute_metrics(run_trial(sc, 0));
  ASSERT_TRUE(a.success) << a.failure_detail;
  EXPECT_EQ(a.success, b.success);
  EXPECT_DOUBLE_EQ(a.traj_length, b.traj_length);
  EXPECT_DOUBLE_EQ(a.traj_time, b.traj_time);
  EXPECT_DOUBLE_EQ(a.e_dev, b.e_dev);
  EXPECT_EQ(a.failed_replans, b.failed_replans);
  EXPECT_GT(steps, 100);
}

TEST(Simulation, BetweenStepsEveryDroneCanBeRead) {
  const Scenario sc = small_forest();
  Simulation sim(sc, 0);
  ASSERT_EQ(sim.map(0).count(map::CellState::kOccupied), 0) << "nothing sensed before the first step";
  for (int k = 0; k < 50 && sim.step(); ++k) {
  }
  ASSERT_FALSE(sim.done());
  // 0.5 s in: cameras have seen the trunks, agents planned and fly.
  std::int64_t seen = 0;
  for (int i = 0; i < sim.size(); ++i) {
    EXPECT_TRUE(sim.in_world(i));
    EXPECT_DOUBLE_EQ(sim.clock_offset(i), 0.0);
    seen += sim.map(i).count(map::CellState::kOccupied);
    ASSERT_TRUE(sim.agent(i).trajectory().has_value()) << "drone " << i;
    EXPECT_GT(sim.state(i).position.x(), sc.swarm.start[i].x()) << "drone " << i << " has not moved";
    EXPECT_EQ(sim.record().drones[i].t.size(), 50u);
  }
  EXPECT_GT(seen, 0);
  EXPECT_EQ(sim.world().cylinders().size(), 2u);
  // Closing early: the record so far, a timeout-free partial trial.
  const TrialRecord r = sim.finish();
  EXPECT_EQ(r.drones[0].t.size(), 50u);
  EXPECT_FALSE(sim.step());
  EXPECT_THROW(sim.finish(), Error);
}

TEST(Simulation, RefusesDronesItDoesNotHaveAndUnknownMethods) {
  Scenario sc = small_forest();
  Simulation sim(sc, 0);
  EXPECT_THROW(sim.state(4), Error);
  EXPECT_THROW(sim.agent(-1), Error);
  EXPECT_THROW(sim.map(7), Error);
  sc.method = "no_such_method";
  EXPECT_THROW(Simulation(sc, 0), Error);
}
