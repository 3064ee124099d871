// vcore::sim::Simulation: a trial driven step by step gives the same record
// as run_trial, exposes every drone's state, agent and map between steps,
// and refuses what it cannot answer.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "vcore/agent/agent.hpp"
#include "vcore/core/error.hpp"
#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/simulation.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {

// Four drones in a line, 14 m to go, and a generous replan budget: every
// plan runs to its end, so two runs of the same trial are identical (a
// budget that ends plans depends on the machine's timing). `planner:` is
// last: a test may add lines under it.
const std::string kFourDrones = R"(swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [14, 0, 0]
  max_speed: 1.5
planner:
  time_budget_ms: 1000
)";

// Four drones past a few trunks.
Scenario small_forest() {
  return parse_scenario(R"(name: sim-steps
seed: 3
time_limit: 40
world:
  bounds: {min: [-3, -8, 0], max: [20, 8, 3]}
  obstacles:
    - {type: cylinder, center: [4.5, -1.5], radius: 0.4, height: 3}
    - {type: cylinder, center: [5.5, 1.5], radius: 0.4, height: 3}
)" + kFourDrones,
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


// Phase times only when asked (each is a system call), and asking for them
// changes nothing else.
TEST(Simulation, TimesItsPhasesOnlyWhenAsked) {
  const Scenario sc = small_forest();
  Simulation plain(sc, 0);
  SimulationOptions o;
  o.profile_phases = true;
  Simulation timed(sc, 0, o);
  for (;;) {
    const bool a = plain.step(), b = timed.step();
    ASSERT_EQ(a, b);
    if (!a) break;
    for (int i = 0; i < sc.swarm.size(); ++i) ASSERT_EQ(plain.state(i).position, timed.state(i).position);
  }
  EXPECT_EQ(plain.phase_times().total(), 0.0);
  const PhaseTimes& p = timed.phase_times();
  EXPECT_GT(p.sense, 0.0);
  EXPECT_GT(p.plan, 0.0);
  EXPECT_GE(p.total(), p.sense + p.plan);
}
// results.json counters: how often each of our additions to the paper's
// method fired, summed over the drones (AgentStats).
TEST(Simulation, CountsTheAdditionsThatFired) {
  const Scenario sc = small_forest();
  Simulation sim(sc, 0);
  while (sim.step()) {
  }
  std::uint64_t sum_dropped = 0, sum_stops = 0;
  for (int i = 0; i < sim.size(); ++i) {
    sum_dropped += sim.agent(i).stats().core_term_dropped;
    sum_stops += sim.agent(i).stats().emergency_stops;
  }
  const TrialRecord r = sim.finish();
  auto counter = [&](const std::string& name) -> long long {
    for (const auto& [k, v] : r.counters)
      if (k == name) return static_cast<long long>(v);
    return -1;
  };
  for (const char* k : {"detours", "failure_detours", "detour_avoids", "escapes", "creeps", "emergency_stops", "core_term_dropped", "core_term_dropped_limits",
                        "core_path_guides", "conflict_stops", "unresolved_searches"})
    EXPECT_GE(counter(k), 0) << k << " missing";
  EXPECT_EQ(counter("core_term_dropped"), static_cast<long long>(sum_dropped));
  EXPECT_EQ(counter("emergency_stops"), static_cast<long long>(sum_stops));
  // A core-path guide is only laid for a plan without J_v.
  EXPECT_LE(counter("core_path_guides"), counter("core_term_dropped"));
}

// planner.profile: paper switches every addition off (their counters stay
// 0, where the default profile's fire on the same trial); a single switch
// turns one back on.
TEST(Simulation, ThePaperProfileSwitchesEveryAdditionOff) {
  const std::string yaml = R"(name: profile
seed: 5
time_limit: 40
world:
  bounds: {min: [-3, -8, 0], max: [20, 8, 3]}
  generators:
    - {type: forest, region: {min: [3, -6], max: [11, 6]}, count: 40, radius: [0.25, 0.4], height: 3,
       min_gap: 0.5, keep_clear: 1.5}
)" + kFourDrones;
  auto counters = [](const Scenario& sc) {
    Simulation sim(sc, 0);
    while (sim.step()) {
    }
    const TrialRecord r = sim.finish();
    std::map<std::string, long long> c;
    for (const auto& [k, v] : r.counters) c[k] = static_cast<long long>(v);
    return c;
  };
  const char* additions[] = {"core_term_dropped", "core_term_dropped_limits", "core_path_guides", "conflict_stops",
                             "varied_retries", "escapes", "detours", "failure_detours", "grown_budgets", "other_topologies"};
  auto ours = counters(parse_scenario(yaml, "p.yaml"));
  long long fired = 0;
  for (const char* k : additions) fired += ours.at(k);
  EXPECT_GT(fired, 0) << "nothing fired with the default profile: this world tests nothing";
  auto paper = counters(parse_scenario(std::string(yaml) + "  profile: paper\n", "p.yaml"));
  for (const char* k : additions) EXPECT_EQ(paper.at(k), 0) << k;
  auto one = counters(parse_scenario(std::string(yaml) + "  profile: paper\n  additions: {varied_retries: true}\n", "p.yaml"));
  EXPECT_EQ(one.at("escapes"), 0);
  EXPECT_EQ(one.at("grown_budgets"), 0);
  EXPECT_EQ(one.at("detours"), 0);
  const agent::Additions all = agent::additions_for(agent::Profile::kVcore);
  const agent::Additions none = agent::additions_for(agent::Profile::kPaper);
  std::set<std::string> names;
  for (const auto& [name, field] : agent::addition_switches()) {
    EXPECT_TRUE(all.*field) << name;
    EXPECT_FALSE(none.*field) << name;
    EXPECT_TRUE(names.insert(name).second) << name << " twice";
  }
  EXPECT_EQ(names.size(), sizeof(agent::Additions) / sizeof(bool));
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

namespace {

// Six drones, a lossy bus with latency: the bus draws a loss per message and
// receiver in publication order, so a publication order that depended on
// the threads would change the trial.
Scenario lossy_forest(const std::string& budget = "time_budget_ms: 1000") {
  return parse_scenario(R"(name: sim-threads
seed: 5
time_limit: 40
world:
  bounds: {min: [-3, -9, 0], max: [20, 9, 3]}
  obstacles:
    - {type: cylinder, center: [4.5, -1.5], radius: 0.4, height: 3}
    - {type: cylinder, center: [5.5, 1.5], radius: 0.4, height: 3}
    - {type: cylinder, center: [7.0, -4.0], radius: 0.3, height: 3}
swarm:
  start: [[0, -5, 1], [0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1], [0, 5, 1]]
  goal_offset: [14, 0, 0]
  max_speed: 1.5
comms: {latency_ms: 20, drop_rate: 0.2}
planner:
  )" + budget + "\n",
                        "sim-threads.yaml");
}

void expect_same_record(const TrialRecord& a, const TrialRecord& b, int threads) {
  SCOPED_TRACE("threads " + std::to_string(threads));
  EXPECT_EQ(a.failure, b.failure);
  ASSERT_EQ(a.drones.size(), b.drones.size());
  for (std::size_t i = 0; i < a.drones.size(); ++i) {
    ASSERT_EQ(a.drones[i].t.size(), b.drones[i].t.size()) << "drone " << i;
    for (std::size_t k = 0; k < a.drones[i].t.size(); ++k)
      ASSERT_EQ(a.drones[i].position[k], b.drones[i].position[k]) << "drone " << i << " sample " << k;
  }
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t e = 0; e < a.events.size(); ++e) {
    EXPECT_EQ(a.events[e].t, b.events[e].t) << "event " << e;
    EXPECT_EQ(a.events[e].drone, b.events[e].drone) << "event " << e;
    EXPECT_EQ(a.events[e].kind, b.events[e].kind) << "event " << e;
  }
  EXPECT_EQ(a.replan_ms.size(), b.replan_ms.size());
  EXPECT_EQ(a.failed_replans, b.failed_replans);
  EXPECT_EQ(a.core_replans, b.core_replans);
  EXPECT_EQ(a.counters, b.counters);
  EXPECT_EQ(a.min_inter_drone_distance, b.min_inter_drone_distance);
}

}  // namespace

TEST(Simulation, AnyThreadCountGivesTheSameRecord) {
  const Scenario sc = lossy_forest();
  for (int threads : {2, 4}) {
    // One thread and `threads` in lockstep: the same states after every
    // step and the same maps along the way.
    Simulation one(sc, 0, SimulationOptions{{}, 1});
    Simulation many(sc, 0, SimulationOptions{{}, threads});
    int steps = 0;
    for (;;) {
      const bool a = one.step(), b = many.step();
      ASSERT_EQ(a, b) << "step " << steps;
      if (!a) break;
      ++steps;
      for (int i = 0; i < sc.swarm.size(); ++i) {
        ASSERT_EQ(one.state(i).position, many.state(i).position) << "drone " << i << " step " << steps;
        if (steps % 100 == 0) {
          ASSERT_EQ(one.map(i).count(map::CellState::kFree), many.map(i).count(map::CellState::kFree))
              << "drone " << i << " step " << steps;
        }
      }
    }
    const TrialRecord ra = one.finish();
    ASSERT_EQ(ra.failure, Failure::kNone) << ra.failure_detail;
    // The bus lost messages: the publication order mattered in this trial.
    bool dropped = false;
    for (const auto& [name, value] : ra.counters) dropped = dropped || (name == "dropped" && value > 0);
    EXPECT_TRUE(dropped);
    EXPECT_GT(steps, 500);
    expect_same_record(ra, many.finish(), threads);
  }
}

TEST(Simulation, ATrialCutByItsWorkBudgetRepeatsOnAnyThreadCount) {
  // A replan budget small enough to cut plans (the default clock, work):
  // the trial is the same on every run and thread count, although the CPU
  // time each plan took is not.
  const Scenario sc = lossy_forest("time_budget_ms: 0.08");
  ASSERT_EQ(sc.planner.budget_clock, "work");
  const TrialRecord ra = run_trial(sc, 0);
  Simulation many(sc, 0, SimulationOptions{{}, 2});
  while (many.step()) {
  }
  const TrialRecord rb = many.finish();
  std::int64_t cuts = 0;
  for (const auto& [name, value] : ra.counters)
    if (name == "budget_cuts") cuts = value;
  EXPECT_GT(cuts, 0) << "the budget cut no plan: the test shows nothing";
  expect_same_record(ra, rb, 2);
  EXPECT_EQ(ra.replan_ms.size(), rb.replan_ms.size());
  EXPECT_NE(ra.replan_ms, rb.replan_ms) << "the CPU times themselves differ run to run";
}

TEST(Simulation, RefusesZeroThreads) {
  EXPECT_THROW(Simulation(small_forest(), 0, SimulationOptions{{}, 0}), Error);
  RunOptions o;
  o.threads = 0;
  EXPECT_THROW(run_trials(small_forest(), o), Error);
}

// sensor.detect_drones: the camera hands each agent sightings of the drones
// in its field of view (here drone 0 flies 3 m behind drone 1 and sees it;
// drone 1 never looks back); off, none. A bad value is refused by name.
TEST(Simulation, CamerasSeeOtherDronesOnlyWhenAsked) {
  auto scenario = [](const std::string& detect) {
    return parse_scenario(R"(name: sightings
seed: 2
time_limit: 30
world:
  bounds: {min: [-3, -6, 0], max: [20, 6, 3]}
swarm:
  start: [[0, 0, 1], [3, 0, 1]]
  goal_offset: [12, 0, 0]
  max_speed: 1.5
sensor:
  detect_drones: )" + detect + R"(
planner:
  time_budget_ms: 1000
)",
                          "sightings.yaml");
  };
  auto counter = [](const TrialRecord& r, const std::string& name) {
    for (const auto& [k, v] : r.counters)
      if (k == name) return static_cast<long long>(v);
    return -1LL;
  };
  Simulation on(scenario("true"), 0);
  while (on.step()) {
  }
  const TrialRecord r_on = on.finish();
  EXPECT_GT(counter(r_on, "sightings"), 10);
  EXPECT_EQ(on.agent(1).stats().sightings, 0u) << "drone 1 looks ahead, away from drone 0";
  EXPECT_GT(on.agent(0).stats().sightings, 10u);
  Simulation off(scenario("false"), 0);
  while (off.step()) {
  }
  EXPECT_EQ(counter(off.finish(), "sightings"), 0);
  try {
    (void)scenario("3");
    FAIL() << "accepted detect_drones: 3";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor.detect_drones"), std::string::npos) << e.what();
  }
}

// restore_core_speed (agent::Additions): a wall wider than either drone
// can see leaves the boundary search unresolved and the core slowed to 0.6x;
// the drone that slowed it keeps looking for the wall's end on its growing
// map (the paper's "continuously search for guide points using the updated
// map") and, once free neighbours show it, re-plans the core at full speed.
// Switched off, the core stays slowed. Both flights stop at 15 s. The
// camera casts a ray per map cell (sensor.ray_spacing_cells 1): with the
// default, coarser rays, cells along a wall beyond its seen part can be
// left free by rays that graze the wall's face, and the local step takes
// them for the wall's end (a false gap: an open fault of the boundary
// step, docs/experiments.md, E5) whenever the flight happens to look that
// way; this test is about the restore, not about that fault.
TEST(Simulation, ASlowedCoreGetsItsSpeedBackOnceTheWallsEndIsSeen) {
  const std::string yaml = R"(name: restore
seed: 1
time_limit: 90
world:
  bounds: {min: [-5, -20, 0], max: [30, 20, 3]}
  obstacles:
    - {type: box, center: [10, -2, 1.5], size: [0.5, 17, 3]}
swarm:
  start: [[0, -1, 1], [0, 1, 1]]
  goal_offset: [22, 0, 0]
  max_speed: 1.5
core: {speed: 1.5, radius_margin: 1.0}
sensor: {ray_spacing_cells: 1}
planner:
  time_budget_ms: 1000
)";
  struct Flown {
    std::uint64_t unresolved = 0, restores = 0;
    double core_speed = 0.0;    // the fastest the cores the drones hold go, from 15 s on
    double slowed_speed = 0.0;  // ... from 0.1 s after the first unresolved search on
  };
  auto fly = [](const Scenario& sc) {
    Simulation sim(sc, 0);
    auto fastest_core = [&sim] {
      double v = 0.0;
      for (int i = 0; i < sim.size(); ++i) {
        const spline::UniformBSpline* c = sim.agent(i).core();
        if (!c) continue;
        for (double t = std::max(sim.time(), c->start_time()); t <= c->end_time(); t += 0.1)
          v = std::max(v, c->velocity(t).norm());
      }
      return v;
    };
    Flown f;
    double first_unresolved = -1.0;
    while (sim.time() < 15.0 && sim.step()) {
      std::uint64_t u = 0;
      for (int i = 0; i < sim.size(); ++i) u += sim.agent(i).stats().unresolved_searches;
      if (u > 0 && first_unresolved < 0.0) first_unresolved = sim.time();
      // (a later search that finds the wall's end re-plans the core at full
      // speed, restore or not: the slow-down is measured before that)
      if (first_unresolved >= 0.0 && f.slowed_speed == 0.0 && sim.time() >= first_unresolved + 0.1)
        f.slowed_speed = fastest_core();
    }
    for (int i = 0; i < sim.size(); ++i) {
      f.unresolved += sim.agent(i).stats().unresolved_searches;
      f.restores += sim.agent(i).stats().core_speed_restores;
    }
    f.core_speed = fastest_core();
    return f;
  };
  const Flown on = fly(parse_scenario(yaml, "r.yaml"));
  const Flown off = fly(parse_scenario(yaml + "  additions: {restore_core_speed: false}\n", "r.yaml"));
  // The slow-down factor is the policy's (agent::AgentPolicy).
  const Flown off80 = fly(parse_scenario(
      yaml + "  additions: {restore_core_speed: false}\n  policy: {unresolved_speed_factor: 0.8}\n", "r.yaml"));
  ASSERT_GT(off80.unresolved, 0u);
  ASSERT_GT(off.unresolved, 0u);
  EXPECT_GT(off80.slowed_speed, off.slowed_speed + 0.1) << "slowed less";
  EXPECT_LT(off80.slowed_speed, 0.85 * 1.5);
  EXPECT_LT(off.slowed_speed, 0.65 * 1.5);
  ASSERT_GT(off.unresolved, 0u) << "a drone saw the wall's end at once: this world tests nothing";
  EXPECT_EQ(off.restores, 0u);
  // (off's core speed at the end is not asserted: a later search that finds
  // the wall's end re-plans the core at full speed restore or not, and
  // whether one does before t = 15 s depends on the flight; since the
  // emergency stop of opt::choose_stop it does.)
  ASSERT_GT(on.unresolved, 0u);
  EXPECT_GT(on.restores, 0u);
  EXPECT_GT(on.core_speed, 0.9 * 1.5) << "restored to 1.5 m/s";
}

// Additions::round_obstacle_ends: a resolved search re-plans the core
// through g_c and, with the addition, through a point level with g_c on the
// approach side and one R past it (core_roundings counts those re-plans).
// Off (section III-C as written), the core passes g_c alone: a shorter
// core, and no rounding counted. Two drones before an 8 m wall whose end
// the first search finds; both flights stop at the first core re-plan.
TEST(Simulation, RoundingTheObstaclesEndLengthensTheCoreAndIsCounted) {
  const std::string yaml = R"(name: rounding
seed: 2
time_limit: 60
world:
  bounds: {min: [-5, -15, 0], max: [30, 15, 3]}
  obstacles:
    - {type: box, center: [10, 0, 1.5], size: [0.5, 8, 3]}
swarm:
  start: [[0, -1, 1], [0, 1, 1]]
  goal_offset: [22, 0, 0]
  max_speed: 1.5
core: {speed: 1.5}
sensor: {ray_spacing_cells: 1}
planner:
  time_budget_ms: 1000
)";
  struct Flown {
    std::uint64_t replans = 0, roundings = 0;
    double length = 0.0;  // of the first re-planned core, from its start to the goal
  };
  auto fly = [](const Scenario& sc) {
    Simulation sim(sc, 0);
    Flown f;
    while (sim.time() < 20.0 && sim.step()) {
      for (int i = 0; i < sim.size(); ++i) {
        f.replans += sim.agent(i).stats().core_replans;
        f.roundings += sim.agent(i).stats().core_roundings;
      }
      if (f.replans > 0) {
        for (int i = 0; i < sim.size(); ++i)
          if (sim.agent(i).stats().core_replans > 0) {
            const spline::UniformBSpline* c = sim.agent(i).core();
            for (double t = c->start_time(); t + 0.05 <= c->end_time(); t += 0.05)
              f.length += (c->position(t + 0.05) - c->position(t)).norm();
            break;
          }
        break;
      }
      f = Flown{};
    }
    return f;
  };
  const Flown on = fly(parse_scenario(yaml, "r.yaml"));
  const Flown off = fly(parse_scenario(yaml + "  additions: {round_obstacle_ends: false}\n", "r.yaml"));
  // Both drones may resolve the search and re-plan the core in one step.
  ASSERT_GE(on.replans, 1u) << "no core re-plan at the wall: this world tests nothing";
  ASSERT_GE(off.replans, 1u);
  EXPECT_EQ(on.roundings, on.replans) << "every re-plan rounds the end";
  EXPECT_EQ(off.roundings, 0u);
  EXPECT_GT(on.length, off.length + 1.0) << "the rounding points lengthen the core";
}
