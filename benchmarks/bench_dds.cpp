// One-way latency of a 30-control-point TrajectoryMsg over DdsTransport on
// loopback (CYCLONEDDS_URI pinned to lo, domains 160/161).
//   BM_DdsOneWayInProcess: two participants in one process; the time from
//     publish() to the receive() that returns the message (serialisation,
//     loopback UDP, take, conversion and validation included).
//   BM_DdsRoundTripTwoProcesses: an echo child process (this program run with
//     --echo-child) sends each trajectory back; one-way ~ round trip / 2.
//   BM_DdsReplanCycleInProcess / BM_DdsReplanCycleTwoProcesses: the
//     end-to-end replan cycle. Drone 0 publishes a trajectory (head-on along
//     drone 1's path); drone 1 (a vcore::agent::Agent, ego_swarm mode, open
//     space, in this process or in a child run with --replan-child) receives
//     it, hands it to on_message, steps at a time its periodic replan is due
//     (the agent replans on its schedule, not on receipt) and publishes its
//     new trajectory, which drone 0 receives. Time: drone 0's publish to the
//     receipt of drone 1's new trajectory; replan_ms is drone 1's plan time
//     (in process only), so transport = cycle - replan.
// Counters: median_us, p99_us, max_us over all iterations of a run.
#include <benchmark/benchmark.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/dds/dds_transport.hpp"
#include "vcore/map/voxel_grid.hpp"

extern char** environ;

using namespace vcore;
using namespace vcore::comm;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kInProcessDomain = 160;
constexpr int kTwoProcessDomain = 161;
constexpr int kReplanInProcessDomain = 162;
constexpr int kReplanTwoProcessDomain = 163;

dds::DdsConfig make_config(int domain, DroneId self) {
  dds::DdsConfig c;
  c.domain_id = domain;
  c.self_id = self;
  c.limits.num_drones = 2;
  return c;
}

TrajectoryMsg make_traj(DroneId sender) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  TrajectoryMsg t;
  t.sender = sender;
  t.spline.degree = 3;
  t.spline.knot_span = 0.3;
  t.spline.control_points.resize(3, 30);
  for (int i = 0; i < 30; ++i) t.spline.control_points.col(i) = Vec3(u(rng), u(rng), u(rng));
  return t;
}

bool wait_matched(const dds::DdsTransport& t, int n) {
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < deadline) {
    if (t.matched_readers(MessageKind::kTrajectory) >= n && t.matched_writers(MessageKind::kTrajectory) >= n)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Busy-polls `rx` until a trajectory with `seq` arrives or 1 s passes.
bool await_seq(dds::DdsTransport& rx, std::uint32_t seq, std::vector<Message>& in) {
  const auto deadline = Clock::now() + std::chrono::seconds(1);
  while (Clock::now() < deadline) {
    in.clear();
    rx.receive(in);
    for (const auto& m : in)
      if (const auto* t = std::get_if<TrajectoryMsg>(&m); t && t->sequence == seq) return true;
    std::this_thread::yield();  // 2 shared cores: let the DDS receive thread run
  }
  return false;
}

void report(benchmark::State& state, std::vector<double>& us, int lost) {
  if (us.empty()) {
    state.SkipWithError("no message arrived");
    return;
  }
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  state.counters["max_us"] = us.back();
  state.counters["lost"] = lost;
}

void BM_DdsOneWayInProcess(benchmark::State& state) {
  setenv("CYCLONEDDS_URI", dds::kLoopbackConfig, 1);
  dds::DdsTransport tx(make_config(kInProcessDomain, 0)), rx(make_config(kInProcessDomain, 1));
  if (!wait_matched(tx, 1)) {
    state.SkipWithError("discovery timed out");
    return;
  }
  TrajectoryMsg t = make_traj(0);
  std::vector<Message> in;
  in.reserve(16);
  std::vector<double> us;
  int lost = 0;
  for (auto _ : state) {
    ++t.sequence;
    const auto t0 = Clock::now();
    tx.publish(t);
    const bool ok = await_seq(rx, t.sequence, in);
    const double dt = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    state.SetIterationTime(dt * 1e-6);
    if (ok) us.push_back(dt); else ++lost;
  }
  report(state, us, lost);
}

// Child: echo every trajectory of drone 0 back as drone 1, for at most 60 s
// or until 3 s pass without a message.
int echo_child() {
  setenv("CYCLONEDDS_URI", dds::kLoopbackConfig, 1);
  dds::DdsTransport t(make_config(kTwoProcessDomain, 1));
  std::vector<Message> in;
  const auto end = Clock::now() + std::chrono::seconds(60);
  auto last = Clock::now();
  while (Clock::now() < end && Clock::now() - last < std::chrono::seconds(3)) {
    in.clear();
    t.receive(in);
    for (auto& m : in)
      if (auto* tr = std::get_if<TrajectoryMsg>(&m)) {
        tr->sender = 1;
        t.publish(m);
        last = Clock::now();
      }
    std::this_thread::yield();
  }
  return 0;
}

std::string g_self;

void BM_DdsRoundTripTwoProcesses(benchmark::State& state) {
  setenv("CYCLONEDDS_URI", dds::kLoopbackConfig, 1);
  char arg0[] = "bench_dds", arg1[] = "--echo-child";
  char* argv[] = {arg0, arg1, nullptr};
  pid_t child = 0;
  if (posix_spawn(&child, g_self.c_str(), nullptr, nullptr, argv, environ) != 0) {
    state.SkipWithError("cannot start the echo process");
    return;
  }
  {
    dds::DdsTransport t(make_config(kTwoProcessDomain, 0));
    std::vector<Message> in;
    std::vector<double> us;
    int lost = 0;
    if (wait_matched(t, 1)) {
      TrajectoryMsg tr = make_traj(0);
      for (auto _ : state) {
        ++tr.sequence;
        const auto t0 = Clock::now();
        t.publish(tr);
        const bool ok = await_seq(t, tr.sequence, in);
        const double dt = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
        state.SetIterationTime(dt * 1e-6);
        if (ok) us.push_back(dt / 2.0); else ++lost;  // one-way estimate
      }
      report(state, us, lost);
    } else {
      state.SkipWithError("discovery with the echo process timed out");
    }
  }
  kill(child, SIGTERM);
  int status = 0;
  waitpid(child, &status, 0);
}

// ---- end-to-end replan cycle ----

agent::AgentConfig replan_agent_config() {
  agent::AgentConfig c;
  c.mode = agent::FormationMode::kNone;
  c.num_drones = 2;
  c.starts = {Vec3(-2, 0, 1), Vec3(0, 0, 1)};
  c.goals = {Vec3(-2, 0, 1), Vec3(20, 0, 1)};
  return c;
}

map::VoxelGridConfig replan_map_config() {
  map::VoxelGridConfig g;
  g.bounds = Box3(Vec3(-5, -10, 0), Vec3(25, 10, 3));
  g.inflation = 0.3;
  return g;
}

/// Drone 0's trajectory: head-on along drone 1's path, from x = 12 to 0 at y = 0.
TrajectoryMsg head_on(std::uint32_t seq, double start_time) {
  TrajectoryMsg t;
  t.sender = 0;
  t.sequence = seq;
  t.spline.degree = 3;
  t.spline.knot_span = 0.3;
  t.spline.start_time = start_time;
  t.spline.control_points.resize(3, 30);
  for (int i = 0; i < 30; ++i) t.spline.control_points.col(i) = Vec3(12.0 - 12.0 * i / 29.0, 0.0, 1.0);
  return t;
}

/// Drone 1's side: a planner that, for every trajectory of drone 0, replans
/// (periodic replan due: now advances by replan_period) and publishes.
struct ReplanSide {
  map::VoxelGrid map{replan_map_config()};
  agent::Agent agent{replan_agent_config(), 1, map};
  double now = 0.0;
  std::vector<double> plan_ms;
  /// Returns whether a trajectory was published.
  bool on(const Message& m, dds::DdsTransport& t) {
    const auto* tr = std::get_if<TrajectoryMsg>(&m);
    if (!tr || tr->sender != 0) return false;
    now += 1.0;  // replan_period: the periodic replan is due
    Message local = m;
    std::get<TrajectoryMsg>(local).spline.start_time = now;  // drone 0 flies head-on from now
    agent.on_message(local, now);
    agent.on_odometry(State{Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero()}, now);
    agent::StepResult r = agent.step(now);
    if (r.replanned) plan_ms.push_back(r.timings.plan_ms);
    bool sent = false;
    for (const auto& o : r.outbox)
      if (std::holds_alternative<TrajectoryMsg>(o)) {
        t.publish(o);
        sent = true;
      }
    return sent;
  }
};

/// Busy-polls `rx` for a trajectory of drone 1 with sequence > `after`.
bool await_reply(dds::DdsTransport& rx, std::uint32_t after, std::uint32_t& got, std::vector<Message>& in,
                 ReplanSide* side = nullptr, dds::DdsTransport* side_tx = nullptr) {
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  std::vector<Message> side_in;
  while (Clock::now() < deadline) {
    if (side) {  // in-process: drone 1 runs in this loop
      side_in.clear();
      side_tx->receive(side_in);
      for (const auto& m : side_in) side->on(m, *side_tx);
    }
    in.clear();
    rx.receive(in);
    for (const auto& m : in)
      if (const auto* t = std::get_if<TrajectoryMsg>(&m); t && t->sender == 1 && t->sequence > after) {
        got = t->sequence;
        return true;
      }
    std::this_thread::yield();
  }
  return false;
}

void BM_DdsReplanCycleInProcess(benchmark::State& state) {
  setenv("CYCLONEDDS_URI", dds::kLoopbackConfig, 1);
  dds::DdsTransport a(make_config(kReplanInProcessDomain, 0)), b(make_config(kReplanInProcessDomain, 1));
  if (!wait_matched(a, 1) || !wait_matched(b, 1)) {
    state.SkipWithError("discovery timed out");
    return;
  }
  ReplanSide side;
  std::vector<Message> in;
  std::vector<double> us;
  int lost = 0;
  std::uint32_t seq = 0, last_reply = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    a.publish(head_on(++seq, 0.0));
    std::uint32_t got = 0;
    const bool ok = await_reply(a, last_reply, got, in, &side, &b);
    const double dt = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    state.SetIterationTime(dt * 1e-6);
    if (ok) {
      us.push_back(dt);
      last_reply = got;
    } else {
      ++lost;
    }
  }
  report(state, us, lost);
  std::sort(side.plan_ms.begin(), side.plan_ms.end());
  if (!side.plan_ms.empty()) {
    state.counters["replan_median_us"] = 1e3 * side.plan_ms[side.plan_ms.size() / 2];
    state.counters["replan_p99_us"] = 1e3 * side.plan_ms[std::min(side.plan_ms.size() - 1, side.plan_ms.size() * 99 / 100)];
  }
}

// Child: drone 1's planner for at most 60 s or until 3 s pass without a message.
int replan_child() {
  setenv("CYCLONEDDS_URI", dds::kLoopbackConfig, 1);
  dds::DdsTransport t(make_config(kReplanTwoProcessDomain, 1));
  ReplanSide side;
  std::vector<Message> in;
  const auto end = Clock::now() + std::chrono::seconds(60);
  auto last = Clock::now();
  while (Clock::now() < end && Clock::now() - last < std::chrono::seconds(3)) {
    in.clear();
    t.receive(in);
    for (const auto& m : in)
      if (side.on(m, t)) last = Clock::now();
    std::this_thread::yield();
  }
  return 0;
}

void BM_DdsReplanCycleTwoProcesses(benchmark::State& state) {
  setenv("CYCLONEDDS_URI", dds::kLoopbackConfig, 1);
  char arg0[] = "bench_dds", arg1[] = "--replan-child";
  char* argv[] = {arg0, arg1, nullptr};
  pid_t child = 0;
  if (posix_spawn(&child, g_self.c_str(), nullptr, nullptr, argv, environ) != 0) {
    state.SkipWithError("cannot start the planner process");
    return;
  }
  {
    dds::DdsTransport a(make_config(kReplanTwoProcessDomain, 0));
    std::vector<Message> in;
    std::vector<double> us;
    int lost = 0;
    std::uint32_t seq = 0, last_reply = 0;
    if (wait_matched(a, 1)) {
      for (auto _ : state) {
        const auto t0 = Clock::now();
        a.publish(head_on(++seq, 0.0));
        std::uint32_t got = 0;
        const bool ok = await_reply(a, last_reply, got, in);
        const double dt = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
        state.SetIterationTime(dt * 1e-6);
        if (ok) {
          us.push_back(dt);
          last_reply = got;
        } else {
          ++lost;
        }
      }
      report(state, us, lost);
    } else {
      state.SkipWithError("discovery with the planner process timed out");
    }
  }
  kill(child, SIGTERM);
  int status = 0;
  waitpid(child, &status, 0);
}

}  // namespace

BENCHMARK(BM_DdsReplanCycleInProcess)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(300);
BENCHMARK(BM_DdsReplanCycleTwoProcesses)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(300);
BENCHMARK(BM_DdsOneWayInProcess)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(2000);
BENCHMARK(BM_DdsRoundTripTwoProcesses)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(2000);

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--echo-child") == 0) return echo_child();
  if (argc > 1 && std::strcmp(argv[1], "--replan-child") == 0) return replan_child();
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  g_self = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string(argv[0]);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
