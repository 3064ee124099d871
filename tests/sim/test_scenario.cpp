// Scenario parser: the documented example parses with the right values, every
// bad-input case names the right file line and field, overrides, and every
// file in scenarios/ parses.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "vcore/agent/agent.hpp"
#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/world.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {

// The complete example of docs/scenarios.md ("A complete example"), verbatim.
const char* kContractExample = R"(name: forest-4-linear          # free text
seed: 1                        # base seed
trials: 30
method: vcore                  # vcore | ego_swarm | ego_formation (list-methods)
time_limit: 120                # s of simulated time per trial

world:
  bounds: {min: [-5, -15, 0], max: [45, 15, 3]}   # flight volume; leaving it = failure
  obstacles:                   # exact shapes, all optional
    - {type: cylinder, center: [10, 0], radius: 1.0, height: 3}   # vertical, from z=0
    - {type: box, center: [15, 0, 1.5], size: [0.4, 10, 3], yaw_deg: 0,
       jitter: [0, 1, 0]}      # optional: centre moved per trial, uniform in +-jitter
  generators:                  # random content, drawn per trial from the trial seed
    - type: forest
      region: {min: [4, -10], max: [32, 10]}
      count: 60                # number of trees
      radius: [0.2, 0.5]       # uniform range, m
      height: 3
      min_gap: 0.8             # min free space between trunks, m
      keep_clear: 1.5          # no trunk within this distance of any start or goal

swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]   # p_i(t_s); N = rows
  goal_offset: [36, 0, 0]      # goal_i = start_i + offset (formation is kept)
  # goals: [[...], ...]        # alternative to goal_offset, one row per drone
  max_speed: 1.5               # scalar or one value per drone, m/s
  max_acc: 3.0                 # m/s^2
  body_radius: 0.2             # m; collision if an obstacle or another body is nearer

core:
  speed: 1.5                   # virtual core cruise speed, m/s; default: the smallest max_speed
  radius_margin: 0.5           # R = xi_max + radius_margin

sensor:                        # forward depth camera, rigidly facing the direction of flight
  fov_deg: [87, 58]            # horizontal, vertical
  range: 5.0                   # m
  rate_hz: 15

comms:
  latency_ms: 0                # one-way, every message
  drop_rate: 0.0               # independent per message and receiver
  # range_m: 30                # optional: beyond it a message is not delivered

planner:                       # paper symbols; every field optional, defaults = paper values
  lambda: {smooth: 1.0, feasibility: 0.1, collision: 0.5, swarm: 0.5, core: 0.5}
  large_obstacle_delta: 4.0    # delta, m
  deviation_tau: 0.5           # tau, m
  check_horizon: 3.0           # T_d, s
  speed_allocation: true       # dynamic maximum speed allocation on/off (for ablations)
  large_obstacle_handling: true
  profile: vcore               # vcore (default, ours) | paper (the method exactly as written)
)";

// A minimal valid scenario; the error cases edit a few lines of it.
const char* kMinimal = R"(world:
  bounds: {min: [-5, -5, 0], max: [20, 5, 3]}
swarm:
  start: [[0, -1, 1], [0, 1, 1]]
  goal_offset: [10, 0, 0]
)";

}  // namespace

TEST(Scenario, ContractExampleParsesWithTheRightValues) {
  const Scenario s = parse_scenario(kContractExample, "example.yaml");
  EXPECT_EQ(s.name, "forest-4-linear");
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.trials, 30);
  EXPECT_EQ(s.method, "vcore");
  EXPECT_DOUBLE_EQ(s.time_limit, 120);
  EXPECT_EQ(s.world.bounds.min(), Vec3(-5, -15, 0));
  EXPECT_EQ(s.world.bounds.max(), Vec3(45, 15, 3));
  ASSERT_EQ(s.world.obstacles.size(), 2u);
  const ObstacleSpec& c = s.world.obstacles[0];
  EXPECT_EQ(c.type, ObstacleSpec::Type::kCylinder);
  EXPECT_EQ(c.center, Vec3(10, 0, 0));
  EXPECT_DOUBLE_EQ(c.radius, 1.0);
  EXPECT_DOUBLE_EQ(c.height, 3.0);
  EXPECT_EQ(c.line, 10);
  const ObstacleSpec& b = s.world.obstacles[1];
  EXPECT_EQ(b.type, ObstacleSpec::Type::kBox);
  EXPECT_EQ(b.center, Vec3(15, 0, 1.5));
  EXPECT_EQ(b.size, Vec3(0.4, 10, 3));
  EXPECT_DOUBLE_EQ(b.yaw_deg, 0);
  EXPECT_EQ(b.jitter, Vec3(0, 1, 0));
  EXPECT_EQ(b.line, 11);
  ASSERT_EQ(s.world.generators.size(), 1u);
  const ForestSpec& f = s.world.generators[0];
  EXPECT_EQ(f.region_min, Vec2(4, -10));
  EXPECT_EQ(f.region_max, Vec2(32, 10));
  EXPECT_EQ(f.count, 60);
  EXPECT_DOUBLE_EQ(f.radius_min, 0.2);
  EXPECT_DOUBLE_EQ(f.radius_max, 0.5);
  EXPECT_DOUBLE_EQ(f.height, 3);
  EXPECT_DOUBLE_EQ(f.min_gap, 0.8);
  EXPECT_DOUBLE_EQ(f.keep_clear, 1.5);
  ASSERT_EQ(s.swarm.size(), 4);
  EXPECT_EQ(s.swarm.start[0], Vec3(0, -3, 1));
  EXPECT_EQ(s.swarm.start[3], Vec3(0, 3, 1));
  ASSERT_TRUE(s.swarm.goal_offset.has_value());
  EXPECT_EQ(s.swarm.goals[2], Vec3(36, 1, 1));
  for (double v : s.swarm.max_speed) EXPECT_DOUBLE_EQ(v, 1.5);
  EXPECT_DOUBLE_EQ(s.swarm.max_acc, 3.0);
  EXPECT_DOUBLE_EQ(s.swarm.body_radius, 0.2);
  EXPECT_DOUBLE_EQ(s.core.speed, 1.5);
  EXPECT_TRUE(s.core.speed_given);
  EXPECT_DOUBLE_EQ(s.core.radius_margin, 0.5);
  EXPECT_DOUBLE_EQ(s.sensor.fov_h_deg, 87);
  EXPECT_DOUBLE_EQ(s.sensor.fov_v_deg, 58);
  EXPECT_DOUBLE_EQ(s.sensor.range, 5);
  EXPECT_DOUBLE_EQ(s.sensor.rate_hz, 15);
  EXPECT_DOUBLE_EQ(s.comms.latency_ms, 0);
  EXPECT_DOUBLE_EQ(s.comms.drop_rate, 0);
  EXPECT_FALSE(s.comms.range_m.has_value());
  EXPECT_DOUBLE_EQ(s.planner.lambda.smooth, 1.0);
  EXPECT_DOUBLE_EQ(s.planner.lambda.feasibility, 0.1);
  EXPECT_DOUBLE_EQ(s.planner.lambda.collision, 0.5);
  EXPECT_DOUBLE_EQ(s.planner.lambda.swarm, 0.5);
  EXPECT_DOUBLE_EQ(s.planner.lambda.core, 0.5);
  EXPECT_DOUBLE_EQ(s.planner.large_obstacle_delta, 4.0);
  EXPECT_DOUBLE_EQ(s.planner.deviation_tau, 0.5);
  EXPECT_DOUBLE_EQ(s.planner.check_horizon, 3.0);
  EXPECT_TRUE(s.planner.speed_allocation);
  EXPECT_TRUE(s.planner.large_obstacle_handling);
  EXPECT_EQ(s.line_of("swarm.max_speed"), 26);
  EXPECT_EQ(s.line_of("swarm.start[1]"), 23);
  EXPECT_EQ(s.line_of("planner.lambda.core"), 45);
}

TEST(Scenario, DefaultsOfAMinimalFileAreTheContractsExampleValues) {
  const Scenario s = parse_scenario(kMinimal, "dir/my-scene.yaml");
  const Scenario e = parse_scenario(kContractExample, "example.yaml");
  EXPECT_EQ(s.name, "my-scene");
  EXPECT_EQ(s.trials, 1);
  EXPECT_EQ(s.method, "vcore");
  EXPECT_EQ(s.seed, e.seed);
  EXPECT_DOUBLE_EQ(s.time_limit, e.time_limit);
  EXPECT_TRUE(s.world.obstacles.empty());
  EXPECT_TRUE(s.world.generators.empty());
  EXPECT_DOUBLE_EQ(s.swarm.max_speed[1], e.swarm.max_speed[0]);
  EXPECT_DOUBLE_EQ(s.swarm.max_acc, e.swarm.max_acc);
  EXPECT_DOUBLE_EQ(s.swarm.body_radius, e.swarm.body_radius);
  EXPECT_DOUBLE_EQ(s.core.speed, e.core.speed);
  EXPECT_FALSE(s.core.speed_given);
  EXPECT_DOUBLE_EQ(s.core.radius_margin, e.core.radius_margin);
  EXPECT_DOUBLE_EQ(s.sensor.fov_h_deg, e.sensor.fov_h_deg);
  EXPECT_DOUBLE_EQ(s.sensor.fov_v_deg, e.sensor.fov_v_deg);
  EXPECT_DOUBLE_EQ(s.sensor.range, e.sensor.range);
  EXPECT_DOUBLE_EQ(s.sensor.rate_hz, e.sensor.rate_hz);
  EXPECT_DOUBLE_EQ(s.planner.lambda.feasibility, e.planner.lambda.feasibility);
  EXPECT_DOUBLE_EQ(s.planner.large_obstacle_delta, e.planner.large_obstacle_delta);
  EXPECT_DOUBLE_EQ(s.planner.deviation_tau, e.planner.deviation_tau);
  EXPECT_DOUBLE_EQ(s.planner.check_horizon, e.planner.check_horizon);
  EXPECT_DOUBLE_EQ(s.planner.speed_allocation_start, 0.0);
  EXPECT_DOUBLE_EQ(s.sim.dt, 0.01);
  EXPECT_DOUBLE_EQ(s.sim.tracking_lag, 0.0);
}

TEST(Scenario, CoreSpeedDefaultsToTheSmallestMaxSpeedAndGoalsListWorks) {
  const Scenario s = parse_scenario(R"(world: {bounds: {min: [-5, -5, 0], max: [20, 5, 3]}}
swarm:
  start: [[0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goals: [[10, -1, 1], [10, 1, 1], [12, 3, 2]]
  max_speed: [2.0, 0.75, 1.5]
comms: {range_m: 30}
sim: {dt: 0.02, tracking_lag: 0.1}
planner: {speed_allocation_start: 2}
)",
                                    "x.yaml");
  EXPECT_DOUBLE_EQ(s.core.speed, 0.75);
  EXPECT_EQ(s.swarm.goals[2], Vec3(12, 3, 2));
  EXPECT_FALSE(s.swarm.goal_offset.has_value());
  EXPECT_DOUBLE_EQ(s.swarm.max_speed[0], 2.0);
  ASSERT_TRUE(s.comms.range_m.has_value());
  EXPECT_DOUBLE_EQ(*s.comms.range_m, 30);
  EXPECT_DOUBLE_EQ(s.sim.dt, 0.02);
  EXPECT_DOUBLE_EQ(s.sim.tracking_lag, 0.1);
  EXPECT_DOUBLE_EQ(s.planner.speed_allocation_start, 2.0);
}

// --- bad input: each case names its line and field --------------------------

struct BadCase {
  const char* what;
  const char* yaml;
  int line;
  const char* field;
  const char* message_part;
};
std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.what; }

class ScenarioBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(ScenarioBad, ThrowsWithLineAndField) {
  const BadCase& c = GetParam();
  try {
    parse_scenario(c.yaml, "bad.yaml");
    FAIL() << "no error for case '" << c.what << "'";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "bad.yaml") << e.what();
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message_part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml:" + std::to_string(c.line)), std::string::npos) << e.what();
  }
}

#define WB "world:\n  bounds: {min: [-5, -5, 0], max: [20, 5, 3]}\n"
#define SW "swarm:\n  start: [[0, -1, 1], [0, 1, 1]]\n  goal_offset: [10, 0, 0]\n"

INSTANTIATE_TEST_SUITE_P(
    AllCases, ScenarioBad,
    ::testing::Values(
        BadCase{"unknown top key", WB SW "trails: 30\n", 6, "trails", "unknown key 'trails'"},
        BadCase{"unknown nested key", WB SW "sensor:\n  fov: [87, 58]\n", 7, "sensor.fov", "unknown key 'fov'"},
        BadCase{"unknown key in flow map", WB "  obstacles:\n    - {type: cylinder, center: [8, 3], radius: 1, hieght: 3}\n" SW,
                4, "world.obstacles[0].hieght", "unknown key"},
        BadCase{"unknown lambda", WB SW "planner:\n  lambda: {smooth: 1, formation: 2}\n", 7, "planner.lambda.formation",
                "unknown key"},
        BadCase{"duplicate key", WB SW "trials: 3\ntrials: 4\n", 7, "trials", "duplicate"},
        BadCase{"wrong type number", WB SW "time_limit: long\n", 6, "time_limit", "expected a number"},
        BadCase{"wrong type integer", WB SW "trials: 2.5\n", 6, "trials", "expected an integer"},
        BadCase{"wrong type bool", WB SW "planner:\n  speed_allocation: maybe\n", 7, "planner.speed_allocation",
                "true or false"},
        BadCase{"wrong type mapping", WB SW "sensor: [1, 2]\n", 6, "sensor", "expected a mapping"},
        BadCase{"wrong type start", WB "swarm:\n  start: 3\n  goal_offset: [10, 0, 0]\n", 4, "swarm.start", "expected a list"},
        BadCase{"missing world", SW, 1, "world", "missing required field"},
        BadCase{"missing bounds", "world:\n  obstacles: []\n" SW, 1, "world.bounds", "missing required field"},
        BadCase{"missing start", WB "swarm:\n  goal_offset: [10, 0, 0]\n", 3, "swarm.start", "missing required field"},
        BadCase{"missing goals", WB "swarm:\n  start: [[0, 0, 1]]\n", 3, "swarm.goal_offset", "missing required field"},
        BadCase{"missing cylinder radius", WB "  obstacles:\n    - {type: cylinder, center: [8, 3]}\n" SW, 4,
                "world.obstacles[0].radius", "missing required field"},
        BadCase{"wrong array length", WB "swarm:\n  start: [[0, -1, 1], [0, 1]]\n  goal_offset: [10, 0, 0]\n", 4,
                "swarm.start[1]", "expected 3 numbers, got 2"},
        BadCase{"wrong max_speed count", WB SW "  max_speed: [1, 2, 3]\n", 6, "swarm.max_speed", "expected 2 numbers"},
        BadCase{"goals count", WB "swarm:\n  start: [[0, -1, 1], [0, 1, 1]]\n  goals: [[5, 0, 1]]\n", 5, "swarm.goals",
                "one goal per drone"},
        BadCase{"both goal forms", WB SW "  goals: [[5, 0, 1], [5, 1, 1]]\n", 6, "swarm.goals", "not both"},
        BadCase{"N = 0", WB "swarm:\n  start: []\n  goal_offset: [10, 0, 0]\n", 4, "swarm.start", "N = 0"},
        BadCase{"body radius 0", WB SW "  body_radius: 0\n", 6, "swarm.body_radius", "must be > 0"},
        BadCase{"negative body radius", WB SW "  body_radius: -0.2\n", 6, "swarm.body_radius", "must be > 0"},
        BadCase{"speed 0", WB SW "  max_speed: 0\n", 6, "swarm.max_speed", "must be > 0"},
        BadCase{"per drone speed negative", WB SW "  max_speed: [1.0,\n    -1.0]\n", 7, "swarm.max_speed[1]",
                "must be > 0"},
        BadCase{"core speed 0", WB SW "core: {speed: 0}\n", 6, "core.speed", "must be > 0"},
        BadCase{"max_acc 0", WB SW "  max_acc: 0\n", 6, "swarm.max_acc", "must be > 0"},
        BadCase{"trials 0", WB SW "trials: 0\n", 6, "trials", "must be >= 1"},
        BadCase{"time limit 0", WB SW "time_limit: 0\n", 6, "time_limit", "must be > 0"},
        BadCase{"drop rate", WB SW "comms:\n  drop_rate: 1.5\n", 7, "comms.drop_rate", "[0, 1]"},
        BadCase{"fov 180", WB SW "sensor:\n  fov_deg: [180, 58]\n", 7, "sensor.fov_deg[0]", "(0, 180)"},
        BadCase{"sensor range 0", WB SW "sensor:\n  range: 0\n", 7, "sensor.range", "must be > 0"},
        BadCase{"sensor rate", WB SW "sensor:\n  rate_hz: -15\n", 7, "sensor.rate_hz", "must be > 0"},
        BadCase{"bounds min >= max", "world:\n  bounds: {min: [-5, 5, 0], max: [20, 5, 3]}\n" SW, 2,
                "world.bounds.min[1]", "must be below max"},
        BadCase{"radius margin 0 (R not above xi_max)", WB SW "core:\n  radius_margin: 0\n", 7, "core.radius_margin",
                "above xi_max"},
        BadCase{"start inside cylinder", WB "  obstacles:\n    - {type: cylinder, center: [0, 1.3], radius: 0.5}\n" SW,
                6, "swarm.start[1]", "inside an obstacle"},
        BadCase{"start inside rotated box",
                WB "  obstacles:\n    - {type: box, center: [1, 0, 1.5], size: [0.2, 3, 3], yaw_deg: 45}\n" SW, 6,
                "swarm.start[1]", "inside an obstacle"},
        BadCase{"goal inside obstacle", WB "  obstacles:\n    - {type: cylinder, center: [10, -1], radius: 0.5}\n" SW,
                7, "swarm.goal_offset", "inside an obstacle"},
        BadCase{"starts too close", WB "swarm:\n  start: [[0, 0, 1],\n          [0, 0.3, 1]]\n  goal_offset: [10, 0, 0]\n",
                5, "swarm.start[1]", "closer than 2 body radii"},
        BadCase{"start outside bounds", WB "swarm:\n  start: [[0, 0, 1], [-6, 0, 1]]\n  goal_offset: [10, 0, 0]\n", 4,
                "swarm.start[1]", "outside world.bounds"},
        BadCase{"goal outside bounds", WB "swarm:\n  start: [[0, 0, 1], [0, 2, 1]]\n  goal_offset: [30, 0, 0]\n", 5,
                "swarm.goal_offset", "outside world.bounds"},
        BadCase{"unknown obstacle type", WB "  obstacles:\n    - {type: sphere, center: [8, 3]}\n" SW, 4,
                "world.obstacles[0].type", "unknown obstacle type"},
        BadCase{"unknown generator type", WB "  generators:\n    - {type: maze, count: 3}\n" SW, 4,
                "world.generators[0].type", "unknown generator type"},
        BadCase{"forest radius range", WB "  generators:\n    - type: forest\n      region: {min: [4, -4], max: [10, 4]}\n      count: 5\n      radius: [0.5, 0.2]\n" SW,
                7, "world.generators[0].radius", "lo <= hi"},
        BadCase{"box size negative", WB "  obstacles:\n    - {type: box, center: [8, 3, 1], size: [1, -1, 3]}\n" SW, 4,
                "world.obstacles[0].size[1]", "must be > 0"},
        BadCase{"yaml syntax", WB SW "sensor: {range: 5\n", 7, "", "syntax"},
        BadCase{"negative seed", WB SW "seed: -3\n", 6, "seed", "must be >= 0"},
        BadCase{"sim dt", WB SW "sim: {dt: 0}\n", 6, "sim.dt", "(0, 0.1]"},
        BadCase{"yaw look-ahead too long", WB SW "sensor: {yaw_look_ahead_s: 6}\n", 6, "sensor.yaw_look_ahead_s",
                "[0, 5]"},
        BadCase{"clock skew negative", WB SW "comms:\n  clock_skew_ms: -5\n", 7, "comms.clock_skew_ms", ">= 0"},
        BadCase{"faults not a list", WB SW "faults: {drone: 1}\n", 6, "faults", "expected a list"},
        BadCase{"fault unknown kind", WB SW "faults:\n  - {drone: 1, at: 2, kind: crashed}\n", 7, "faults[0].kind",
                "unknown kind 'crashed'"},
        BadCase{"fault drone out of range", WB SW "faults:\n  - {drone: 0, at: 1, kind: down}\n  - {drone: 2, at: 1, kind: down}\n",
                8, "faults[1].drone", "not in the swarm"},
        BadCase{"fault drone negative", WB SW "faults:\n  - {drone: -1, at: 1, kind: down}\n", 7, "faults[0].drone", ">= 0"},
        BadCase{"fault negative time", WB SW "faults:\n  - {drone: 1, at: -2, kind: silent}\n", 7, "faults[0].at", ">= 0"},
        BadCase{"fault infinite time", WB SW "faults:\n  - {drone: 1, at: .inf, kind: silent}\n", 7, "faults[0].at",
                "finite"},
        BadCase{"fault missing kind", WB SW "faults:\n  - {drone: 1, at: 2}\n", 7, "faults[0].kind", "missing"},
        BadCase{"fault unknown key", WB SW "faults:\n  - {drone: 1, at: 2, kind: down, why: rain}\n", 7,
                "faults[0].why", "unknown key"},
        BadCase{"unknown profile", WB SW "planner:\n  profile: ego\n", 7, "planner.profile", "unknown profile 'ego'"},
        BadCase{"unknown budget clock", WB SW "planner:\n  budget_clock: wall\n", 7, "planner.budget_clock",
                "unknown budget clock 'wall'"},
        BadCase{"unknown addition", WB SW "planner:\n  additions: {detours: false, teleport: true}\n", 7,
                "planner.additions.teleport", "unknown key 'teleport'"},
        BadCase{"addition not a bool", WB SW "planner:\n  additions: {detours: sometimes}\n", 7,
                "planner.additions.detours", "true or false"},
        BadCase{"unknown policy field", WB SW "planner:\n  policy: {detection_period: 0.5, patience: 3}\n", 7,
                "planner.policy.patience", "unknown key 'patience'"},
        BadCase{"policy period zero", WB SW "planner:\n  policy: {detection_period: 0}\n", 7,
                "planner.policy.detection_period", "must be > 0"},
        BadCase{"policy count not whole", WB SW "planner:\n  policy: {escape_after: 2.5}\n", 7,
                "planner.policy.escape_after", "whole number"},
        BadCase{"policy speed-up after unresolved", WB SW "planner:\n  policy: {unresolved_speed_factor: 1.2}\n", 7,
                "planner.policy.unresolved_speed_factor", "<= 1"},
        BadCase{"policy timeout beyond lifetime", WB SW "planner:\n  policy: {search_lifetime: 0.2}\n", 7,
                "planner.policy.local_search_timeout", "<= search_lifetime"},
        BadCase{"two faults for one drone", WB SW "faults:\n  - {drone: 1, at: 2, kind: down}\n  - {drone: 1, at: 3, kind: silent}\n",
                8, "faults[1].drone", "already has a fault"}));

TEST(Scenario, FaultsAndClockSkewParse) {
  const Scenario s = parse_scenario(WB SW "comms: {clock_skew_ms: 50}\nfaults:\n  - {drone: 1, at: 9.5, kind: silent}\n"
                                          "  - {drone: 0, at: 0, kind: down}\n",
                                    "f.yaml");
  EXPECT_DOUBLE_EQ(s.comms.clock_skew_ms, 50.0);
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_EQ(s.faults[0].drone, 1);
  EXPECT_DOUBLE_EQ(s.faults[0].at, 9.5);
  EXPECT_EQ(s.faults[0].kind, FaultSpec::Kind::kSilent);
  EXPECT_EQ(s.faults[1].drone, 0);
  EXPECT_EQ(s.faults[1].kind, FaultSpec::Kind::kDown);
  EXPECT_STREQ(to_string(FaultSpec::Kind::kDown), "down");
  EXPECT_TRUE(parse_scenario(kMinimal, "m.yaml").faults.empty());
}

TEST(Scenario, BudgetClockParsesAndDefaultsToWork) {
  EXPECT_EQ(parse_scenario(kMinimal, "m.yaml").planner.budget_clock, "work");
  EXPECT_EQ(parse_scenario(WB SW "planner:\n  budget_clock: cpu\n", "c.yaml").planner.budget_clock, "cpu");
  EXPECT_EQ(agent_config(parse_scenario(kMinimal, "m.yaml"), 0).planner.budget_clock, opt::BudgetClock::kWork);
  EXPECT_EQ(agent_config(parse_scenario(WB SW "planner:\n  budget_clock: cpu\n", "c.yaml"), 0).planner.budget_clock,
            opt::BudgetClock::kCpuTime);
}

TEST(Scenario, ProfileAndAdditionsParse) {
  EXPECT_EQ(parse_scenario(kMinimal, "m.yaml").planner.profile, "vcore");
  EXPECT_TRUE(parse_scenario(kMinimal, "m.yaml").planner.additions.empty());
  const Scenario s =
      parse_scenario(WB SW "planner:\n  profile: paper\n  additions: {detours: true, escapes: false}\n", "p.yaml");
  EXPECT_EQ(s.planner.profile, "paper");
  ASSERT_EQ(s.planner.additions.size(), 2u);
  EXPECT_EQ(s.planner.additions[0].first, "detours");
  EXPECT_TRUE(s.planner.additions[0].second);
  EXPECT_EQ(s.planner.additions[1].first, "escapes");
  EXPECT_FALSE(s.planner.additions[1].second);
}

TEST(Scenario, PolicyFieldsParseInFileOrder) {
  EXPECT_TRUE(parse_scenario(kMinimal, "m.yaml").planner.policy.empty());
  const Scenario s = parse_scenario(WB SW "planner:\n  policy: {search_cooldown: 0, escape_after: 5}\n", "p.yaml");
  ASSERT_EQ(s.planner.policy.size(), 2u);
  EXPECT_EQ(s.planner.policy[0].first, "search_cooldown");
  EXPECT_DOUBLE_EQ(s.planner.policy[0].second, 0.0);
  EXPECT_EQ(s.planner.policy[1].first, "escape_after");
  EXPECT_DOUBLE_EQ(s.planner.policy[1].second, 5.0);
  const agent::AgentConfig ac = agent_config(s, 0);  // onto the agent's config
  EXPECT_DOUBLE_EQ(ac.policy.search_cooldown, 0.0);
  EXPECT_EQ(ac.policy.escape_after, 5);
  EXPECT_DOUBLE_EQ(ac.policy.detection_period, agent::AgentPolicy{}.detection_period);
}

TEST(Scenario, CameraYawLooksAheadOneSecondByDefault) {
  EXPECT_DOUBLE_EQ(parse_scenario(kMinimal, "m.yaml").sensor.yaw_look_ahead_s, 1.0);
  EXPECT_DOUBLE_EQ(parse_scenario(WB SW "sensor: {yaw_look_ahead_s: 0}\n", "y.yaml").sensor.yaw_look_ahead_s, 0.0);
}

TEST(Scenario, EmptyFileIsAnError) {
  EXPECT_THROW(parse_scenario("", "e.yaml"), ScenarioError);
  EXPECT_THROW(parse_scenario("# only a comment\n", "e.yaml"), ScenarioError);
}

TEST(Scenario, MissingFileIsAScenarioError) {
  try {
    load_scenario("/nonexistent/dir/none.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dir/none.yaml");
  }
}

TEST(Scenario, OverridesSetSpeedsTrialsSeedMethod) {
  Scenario s = parse_scenario(kContractExample, "example.yaml");
  Overrides o;
  o.trials = 5;
  o.seed = 42;
  o.method = "ego_swarm";
  o.speed = 2.0;
  apply_overrides(s, o);
  EXPECT_EQ(s.trials, 5);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.method, "ego_swarm");
  for (double v : s.swarm.max_speed) EXPECT_DOUBLE_EQ(v, 2.0);
  EXPECT_DOUBLE_EQ(s.core.speed, 2.0);

  Overrides bad;
  bad.speed = -1;
  try {
    apply_overrides(s, bad);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "--speed");
    EXPECT_EQ(e.line(), 0);
  }
  Overrides bad_trials;
  bad_trials.trials = 0;
  EXPECT_THROW(apply_overrides(s, bad_trials), ScenarioError);
}

TEST(Scenario, FailUsesTheRecordedLine) {
  const Scenario s = parse_scenario(kContractExample, "example.yaml");
  try {
    s.fail("method", "unknown method 'vcore'");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "method");
  }
}

TEST(Scenario, EveryFileInScenariosDirParsesAndBuildsAWorld) {
  const std::filesystem::path dir = std::filesystem::path(VCORE_SOURCE_DIR) / "scenarios";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(entry.path().string()));
    const World w = build_world(s, s.seed);
    for (const GeneratorReport& g : w.generator_reports()) EXPECT_EQ(g.placed, g.requested);
    for (int i = 0; i < s.swarm.size(); ++i) {
      EXPECT_GE(w.distance(s.swarm.start[i]), s.swarm.body_radius);
      EXPECT_GE(w.distance(s.swarm.goals[i]), s.swarm.body_radius);
    }
    ++n;
  }
  EXPECT_GE(n, 10);
}
