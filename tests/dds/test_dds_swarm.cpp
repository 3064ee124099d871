// Swarms of vcore-node processes over Cyclone DDS, launched and watched by
// `vcore-sim run --transport dds`. Every run is pinned to loopback
// (CYCLONEDDS_URI and the programs' own loopback config), has its own domain
// id (210 ..), and is bounded: the simulated time limits are small, and
// `timeout` kills vcore-sim (its nodes die with it) past a wall budget.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <iostream>
#include <thread>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "vcore/dds/dds_transport.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct SwarmRun {
  int status = -1;        // exit status of vcore-sim
  double wall_s = 0.0;    // wall time of the run
  json results, nodes;
  std::string command, output;
  std::string out;  // the run's output directory
};

/// vcore-sim run SCENARIO --transport dds --domain D --out DIR EXTRA, at most budget_s wall seconds.
SwarmRun run_dds(const std::string& scenario, int domain, double time_scale, const std::string& extra, int budget_s) {
  setenv("CYCLONEDDS_URI", vcore::dds::kLoopbackConfig, 1);
  const std::string out = (fs::temp_directory_path() / ("vcore-dds-test-" + std::to_string(domain))).string();
  fs::remove_all(out);
  SwarmRun r;
  r.out = out;
  std::ostringstream cmd;
  cmd << "timeout -s KILL " << budget_s << " '" << VCORE_SIM_BINARY << "' run '" << VCORE_SOURCE_DIR
      << "/tests/dds/scenarios/" << scenario << "' --transport dds --domain " << domain << " --time-scale "
      << time_scale << " --no-plots --quiet --out '" << out << "' " << extra << " > '" << out << ".log' 2>&1";
  r.command = cmd.str();
  const auto t0 = std::chrono::steady_clock::now();
  const int st = std::system(r.command.c_str());
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream log(out + ".log");
  r.output.assign(std::istreambuf_iterator<char>(log), {});
  std::ifstream rf(out + "/results.json"), nf(out + "/nodes.json");
  if (rf) r.results = json::parse(rf);
  if (nf) r.nodes = json::parse(nf);
  return r;
}

std::string describe(const SwarmRun& r) {
  std::ostringstream s;
  s << "command: " << r.command << "\nexit " << r.status << ", wall " << r.wall_s << " s\noutput:\n"
    << r.output << "\nruns[0]: " << (r.results.contains("runs") ? r.results["runs"][0].dump() : "none")
    << "\nnodes: " << r.nodes.dump();
  // The end of each node's own log (its planner's messages at the run's
  // --log-level): what a failure in CI leaves to diagnose it with.
  for (int i = 0; fs::exists(r.out + "/nodes/trial0-drone" + std::to_string(i) + ".log"); ++i) {
    std::ifstream f(r.out + "/nodes/trial0-drone" + std::to_string(i) + ".log");
    std::deque<std::string> tail;
    for (std::string line; std::getline(f, line);) {
      tail.push_back(line);
      if (tail.size() > 25) tail.pop_front();
    }
    s << "\nnode " << i << " log, last " << tail.size() << " lines:";
    for (const auto& l : tail) s << "\n  " << l;
  }
  return s.str();
}


}  // namespace

// Four processes fly E1 (formation maintenance, shortened to 12 m) to success.
TEST(DdsSwarm, FourNodesFlyE1ToSuccess) {
  const SwarmRun r = run_dds("e1-short.yaml", 210, 2.0, "", 120);
  ASSERT_EQ(r.status, 0) << describe(r);
  ASSERT_TRUE(r.results.contains("runs")) << describe(r);
  const json& t = r.results["runs"][0];
  EXPECT_TRUE(t["success"].get<bool>()) << describe(r);
  EXPECT_GT(t["e_dev_samples"].get<int>(), 0) << describe(r);
  ASSERT_EQ(r.nodes.size(), 4u) << describe(r);
  for (const auto& n : r.nodes) {
    EXPECT_EQ(n["outcome"], "arrived") << describe(r);
    EXPECT_EQ(n["exit_code"], 0) << describe(r);
    EXPECT_GT(n["states_received"].get<int>(), 20) << describe(r);
    // Every drone heard every other drone's trajectories over DDS.
    for (int j = 0; j < 4; ++j)
      if (j != n["drone"].get<int>()) {
        EXPECT_GT(n["trajectories_from"][j].get<int>(), 0) << describe(r);
      }
  }
}

// Four processes fly E4 with the 8 m wall (seed 1) over DDS to success,
// and the large-obstacle solution is measured from the nodes' step logs.
TEST(DdsSwarm, FourNodesFlyE4Wall8ToSuccess) {
  const SwarmRun r = run_dds("e4-wall-8.yaml", 211, 1.0, "--log-level info", 150);
  ASSERT_EQ(r.status, 0) << describe(r);
  ASSERT_TRUE(r.results.contains("runs")) << describe(r);
  const json& t = r.results["runs"][0];
  EXPECT_TRUE(t["success"].get<bool>()) << describe(r);
  EXPECT_GE(t["core_replans"].get<int>(), 1) << describe(r);
  EXPECT_GE(t["solution_ms"].size(), 1u) << "no large-obstacle solution measured\n" << describe(r);
  // The nodes' agent counters reach results.json as in-process runs give them.
  ASSERT_TRUE(t.contains("counters")) << describe(r);
  EXPECT_GT(t["counters"].value("accepted", 0L), 0) << describe(r);
  for (const char* name : {"trajectory_resends", "detours", "edge_exits", "guides", "budget_cuts"})
    EXPECT_TRUE(t["counters"].contains(name)) << name << "\n" << describe(r);
  EXPECT_GE(t["counters"].value("guides", 0L), 1) << "ALAS guide points were set\n" << describe(r);
  for (const auto& n : r.nodes) {
    EXPECT_EQ(n["outcome"], "arrived") << describe(r);
    EXPECT_EQ(n["exit_code"], 0) << describe(r);
  }
}

// The same flight on a busy computer: as many spinning threads as cores
// share the machine with the four nodes for the whole flight. The nodes
// plan for when their (late) results will be flown, so the flight still
// succeeds; the report shows how late the steps ran.
TEST(DdsSwarm, E4Wall8FliesWithACpuHogSharingTheMachine) {
  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  const unsigned n_hogs = std::max(2u, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < n_hogs; ++i)
    hogs.emplace_back([&stop] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  const SwarmRun r = run_dds("e4-wall-8.yaml", 214, 1.0, "--log-level info", 150);
  stop = true;
  for (auto& h : hogs) h.join();
  ASSERT_EQ(r.status, 0) << describe(r);
  ASSERT_TRUE(r.results.contains("runs")) << describe(r);
  const json& t = r.results["runs"][0];
  EXPECT_TRUE(t["success"].get<bool>()) << describe(r);
  ASSERT_EQ(r.nodes.size(), 4u) << describe(r);
  double worst = 0.0;
  for (const auto& n : r.nodes) {
    EXPECT_EQ(n["outcome"], "arrived") << describe(r);
    ASSERT_TRUE(n.contains("max_step_latency_s")) << describe(r);
    // The node report counts what arrived and what was refused, per layer.
    ASSERT_TRUE(n.contains("messages") && n["messages"].contains("agent")) << describe(r);
    EXPECT_GT(n["messages"]["agent"]["accepted"].get<long>(), 0) << describe(r);
    EXPECT_EQ(n["messages"]["transport"]["refused"].get<long>(), 0) << describe(r);
    worst = std::max(worst, n["max_step_latency_s"].get<double>());
  }
  RecordProperty("max_step_latency_s", std::to_string(worst));
  std::cout << "slowest node step under load: " << worst << " s\n";
}

// One node is SIGKILLed in flight (an injected `down` fault): the others
// neither crash nor wait forever, the run lists the fault and reports the
// lost drone, and the trial is judged on the others.
TEST(DdsSwarm, KilledNodeIsReportedLostOthersFinish) {
  const SwarmRun r = run_dds("e1-short.yaml", 212, 2.0, "--kill 2@4", 120);
  ASSERT_EQ(r.status, 0) << describe(r);
  ASSERT_TRUE(r.results.contains("runs")) << describe(r);
  const json& t = r.results["runs"][0];
  ASSERT_EQ(t["faults"].size(), 1u) << describe(r);
  EXPECT_EQ(t["faults"][0]["drone"], 2) << describe(r);
  EXPECT_EQ(t["faults"][0]["kind"], "down") << describe(r);
  ASSERT_EQ(t["outcome"].size(), 4u) << describe(r);
  EXPECT_EQ(t["outcome"][2], "down") << describe(r);
  bool others_arrived = true;
  for (int i : {0, 1, 3}) others_arrived = others_arrived && t["outcome"][i] == "arrived";
  EXPECT_EQ(t["success"].get<bool>(), others_arrived) << describe(r);
  ASSERT_EQ(r.nodes.size(), 4u) << describe(r);
  for (const auto& n : r.nodes) {
    if (n["drone"] == 2) {
      EXPECT_TRUE(n["lost"].get<bool>()) << describe(r);
      EXPECT_EQ(n["exit_code"], -9) << describe(r);
      continue;
    }
    EXPECT_FALSE(n["lost"].get<bool>()) << describe(r);
    const std::string o = n["outcome"];
    // finished (arrived) or stopped safely at the time limit; never crashed
    EXPECT_TRUE(o == "arrived" || o == "time_limit") << describe(r);
  }
  // Bounded: the others did not wait for the lost drone until a wall timeout.
  EXPECT_LT(r.wall_s, 2.0 + 50.0 / 2.0 + 15.0) << describe(r);
}

// A node that starts late (drone 3 joins at t = 3 s) joins the swarm: the
// drones already flying receive its trajectories and it flies to its goal.
TEST(DdsSwarm, LateNodeJoinsTheSwarm) {
  const SwarmRun r = run_dds("e1-short.yaml", 213, 2.0, "--late 3@3", 120);
  ASSERT_EQ(r.status, 0) << describe(r);
  ASSERT_TRUE(r.results.contains("runs")) << describe(r);
  const json& t = r.results["runs"][0];
  ASSERT_EQ(r.nodes.size(), 4u) << describe(r);
  for (const auto& n : r.nodes) {
    EXPECT_FALSE(n["lost"].get<bool>()) << describe(r);
    if (n["drone"] != 3) {
      EXPECT_GT(n["trajectories_from"][3].get<int>(), 0) << "did not see the late node\n" << describe(r);
    }
  }
  EXPECT_EQ(r.nodes[3]["outcome"], "arrived") << describe(r);
  ASSERT_TRUE(t["arrival_time"][3].is_number()) << describe(r);
  EXPECT_GT(t["arrival_time"][3].get<double>(), 3.0) << describe(r);
  EXPECT_TRUE(t["success"].get<bool>()) << describe(r);
}
