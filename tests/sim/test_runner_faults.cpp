// The in-process simulator's faults and clock skew: a silent or removed
// drone does not hold the others back, the trial is judged on the drones
// without a fault, results list every drone's outcome, and per-drone clock
// offsets are drawn from the trial seed.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {

// Four drones `length` m (14 by default) across open space (no obstacles:
// the faults are the test).
std::string open_flight(const std::string& extra, int length = 14, int time_limit = 60) {
  const std::string l = std::to_string(length);
  return "name: open-faults\nseed: 7\ntime_limit: " + std::to_string(time_limit) +
         "\nworld:\n  bounds: {min: [-3, -8, 0], max: [" + std::to_string(length + 6) +
         ", 8, 3]}\nswarm:\n  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]\n  goal_offset: [" + l +
         ", 0, 0]\n  max_speed: 1.5\n" + extra;
}

TrialMetrics fly(const std::string& yaml, const std::string& method = "vcore") {
  Scenario sc = parse_scenario(yaml, "faults.yaml");
  sc.method = method;
  return compute_metrics(run_trial(sc, 0));
}

}  // namespace

TEST(RunnerFaults, NoFaultBaseline) {
  const TrialMetrics m = fly(open_flight(""));
  ASSERT_TRUE(m.success) << m.failure_detail;
  ASSERT_EQ(m.outcome.size(), 4u);
  for (const auto& o : m.outcome) EXPECT_EQ(o, "arrived");
  EXPECT_TRUE(m.faults.empty());
}

// Drone 2 leaves the world at t = 2 s, drone 1 falls silent at t = 3 s: the
// two others arrive about when they do without faults (nobody waits), the
// removed drone is "down", and the silent one flies on on its own plan.
TEST(RunnerFaults, SilentAndDownDronesDoNotHoldTheOthersBack) {
  const TrialMetrics ref = fly(open_flight(""));
  ASSERT_TRUE(ref.success) << ref.failure_detail;
  const TrialMetrics m = fly(open_flight("faults:\n  - {drone: 2, at: 2.0, kind: down}\n"
                                         "  - {drone: 1, at: 3.0, kind: silent}\n"));
  ASSERT_TRUE(m.success) << m.failure_detail;
  ASSERT_EQ(m.faults.size(), 2u);
  EXPECT_EQ(m.faults[0].drone, 2);
  EXPECT_EQ(m.faults[0].kind, "down");
  EXPECT_EQ(m.faults[1].kind, "silent");
  EXPECT_EQ(m.outcome[2], "down");
  EXPECT_EQ(m.outcome[0], "arrived");
  EXPECT_EQ(m.outcome[3], "arrived");
  EXPECT_EQ(m.outcome[1], "arrived") << "the silent drone should still fly its own plan home";
  for (int i : {0, 3}) EXPECT_LT(m.arrival_time[i], ref.arrival_time[i] + 3.0) << "drone " << i << " waited";
  EXPECT_LT(m.max_stall_s, 2.0);
  // The silent drone's messages are muted from t = 3 s on, not dropped by the link.
  bool has_muted = false;
  for (const auto& [name, value] : m.counters)
    if (name == "muted") has_muted = value > 0;
  EXPECT_TRUE(has_muted);
}

// The core planner is gone before it sends anything: the others plan a
// stand-in core after core_wait_timeout and arrive.
TEST(RunnerFaults, CorePlannerDownAtTheStart) {
  const TrialMetrics m = fly(open_flight("faults:\n  - {drone: 0, at: 0, kind: down}\n"));
  ASSERT_TRUE(m.success) << m.failure_detail;
  EXPECT_EQ(m.outcome[0], "down");
  std::uint64_t timeouts = 0;
  for (const auto& [name, value] : m.counters)
    if (name == "core_timeouts") timeouts = value;
  EXPECT_GE(timeouts, 1u);
  for (int i = 1; i < 4; ++i) EXPECT_EQ(m.outcome[i], "arrived");
}

// A fault only exempts the faulted drone: a baseline with one drone down
// still needs the other three home.
TEST(RunnerFaults, BaselineWithADownDrone) {
  const TrialMetrics m = fly(open_flight("faults:\n  - {drone: 3, at: 1.0, kind: down}\n"), "ego_swarm");
  ASSERT_TRUE(m.success) << m.failure_detail;
  EXPECT_EQ(m.outcome[3], "down");
  EXPECT_TRUE(std::isfinite(m.traj_time));
}

// comms.clock_skew_ms draws one offset per drone in [-S, S] from the trial
// seed (the same for the same seed), and the formation still arrives.
TEST(RunnerFaults, ClockSkewIsDrawnPerDroneAndTolerated) {
  const std::string yaml = open_flight("comms: {clock_skew_ms: 50}\n");
  const TrialMetrics a = fly(yaml);
  ASSERT_TRUE(a.success) << a.failure_detail;
  ASSERT_EQ(a.clock_offsets.size(), 4u);
  bool any_nonzero = false;
  for (double o : a.clock_offsets) {
    EXPECT_LE(std::abs(o), 0.050 + 1e-12);
    any_nonzero = any_nonzero || std::abs(o) > 1e-6;
  }
  EXPECT_TRUE(any_nonzero);
  Scenario sc = parse_scenario(yaml, "faults.yaml");
  const TrialRecord again = run_trial(sc, 0);
  EXPECT_EQ(again.clock_offsets, a.clock_offsets);
  const TrialRecord other = run_trial(sc, 1);
  EXPECT_NE(other.clock_offsets, a.clock_offsets) << "offsets do not depend on the trial seed";
  EXPECT_TRUE(fly(open_flight("")).clock_offsets == std::vector<double>(4, 0.0));
}

// Additions::lost_link_layer: drone 1 falls silent at t = 1 s on a 30 m
// flight. Hearing nobody after lost_link_age (1.5 s), it climbs to its
// goal's altitude + lost_link_altitude_offset (0.8 m) and comes down only
// above its goal; the three others, which still hear each other,
// keep the formation's altitude. Switched off, the silent drone stays at
// the formation's altitude too. Both flights arrive.
TEST(RunnerFaults, ADroneThatHearsNobodyFliesOnTheSeparationLayer) {
  const std::string base = open_flight("faults:\n  - {drone: 1, at: 1.0, kind: silent}\n", 30, 80);
  auto peak = [](const TrialRecord& r, int i) {
    double z = -1e9;
    for (const Vec3& p : r.drones[static_cast<std::size_t>(i)].position) z = std::max(z, p.z());
    return z;
  };
  auto counter = [](const TrialMetrics& m, const std::string& name) {
    for (const auto& [k, v] : m.counters)
      if (k == name) return static_cast<long long>(v);
    return -1LL;
  };
  Scenario on_sc = parse_scenario(base, "faults.yaml");
  const TrialRecord on = run_trial(on_sc, 0);
  const TrialMetrics mon = compute_metrics(on);
  ASSERT_TRUE(mon.success) << mon.failure_detail;
  EXPECT_EQ(mon.outcome[1], "arrived");
  EXPECT_EQ(counter(mon, "lost_link_layers"), 1) << "only the silent drone hears nobody";
  // Additions::quiet_paths: each of the three lays the silent drone's path
  // out once, and the silent drone each of theirs.
  EXPECT_EQ(counter(mon, "quiet_paths"), 6);
  EXPECT_GT(peak(on, 1), 1.0 + 0.6) << "the silent drone did not take the layer";
  for (int i : {0, 2, 3}) EXPECT_LT(peak(on, i), 1.0 + 0.3) << "drone " << i << " left the formation's altitude";
  // It leaves the layer only above its goal (lost_link_descent_radius,
  // 1 m) and comes down onto it.
  const Vec3 goal1(30, -1, 1);
  const auto& p1 = on.drones[1].position;
  std::size_t last_high = 0;
  for (std::size_t k = 0; k < p1.size(); ++k)
    if (p1[k].z() > 1.0 + 0.6) last_high = k;
  ASSERT_GT(last_high, 0u);
  EXPECT_LT((p1[last_high] - goal1).head<2>().norm(), 1.0 + 0.1) << "left the layer away from its goal";
  EXPECT_LT((p1.back() - goal1).norm(), 0.5) << "it comes down to its goal";

  Scenario off_sc = parse_scenario(base + "planner:\n  additions: {lost_link_layer: false}\n", "faults.yaml");
  const TrialRecord off = run_trial(off_sc, 0);
  const TrialMetrics moff = compute_metrics(off);
  ASSERT_TRUE(moff.success) << moff.failure_detail;
  EXPECT_EQ(counter(moff, "lost_link_layers"), 0);
  EXPECT_LT(peak(off, 1), 1.0 + 0.3);
}

// A drone that hears nobody climbs to its layer within a few metres and is
// held there, not only led there by a goal a planning horizon out: in the
// calibrated forest with drone 1 silent from t = 3 s ("Links and faults",
// row e3-silent-3), trial seed 12 had it sink from 1.8 m to 1.65 m onto
// drone 2 below (a collision at 7.4 s), and seed 17 had it take 10 s to
// rise 0.55 m (a collision at 17.2 s with drone 2 under it). It now
// reaches the layer within 3 s of hearing nobody (t = 4.5 s) and stays on
// it until it is over its goal.
class SilentLayer : public ::testing::TestWithParam<int> {};
TEST_P(SilentLayer, ASilentDroneClimbsToAndIsHeldOnItsLayerInTheForest) {
  std::ifstream in(std::string(VCORE_SOURCE_DIR) + "/scenarios/e3-forest.yaml");
  std::stringstream text;
  text << in.rdbuf();
  ASSERT_FALSE(text.str().empty());
  Scenario sc = parse_scenario(text.str() + "\nfaults:\n  - {drone: 1, at: 3, kind: silent}\n", "e3-silent-3.yaml");
  sc.seed = static_cast<std::uint64_t>(GetParam());
  const TrialRecord r = run_trial(sc, 0);
  const TrialMetrics m = compute_metrics(r);
  EXPECT_TRUE(m.success) << m.failure_detail;
  const auto& p = r.drones[1].position;
  const auto& t = r.drones[1].t;
  const Vec3 goal = sc.swarm.goals[1];
  const double layer = goal.z() + 0.8;  // AgentPolicy::lost_link_altitude_offset
  std::size_t k = 0;
  while (k < p.size() && p[k].z() < layer - 0.05) ++k;
  ASSERT_LT(k, p.size()) << "the silent drone never reached its layer";
  EXPECT_LT(t[k], 3.0 + 1.5 + 3.0) << "it took until t = " << t[k] << " s to reach its layer";
  double lowest = layer;
  for (; k < p.size() && (p[k] - goal).head<2>().norm() > 1.0; ++k) lowest = std::min(lowest, p[k].z());
  EXPECT_GT(lowest, layer - 0.1) << "the silent drone sank from its layer";
}
INSTANTIATE_TEST_SUITE_P(RunnerFaults, SilentLayer, ::testing::Values(12, 17));
