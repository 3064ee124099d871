// vcore-node: one drone of a swarm as its own process (docs/integration.md,
// "Trying it: one process per drone").
//   vcore-node SCENARIO.yaml --id I [--trial K] [--domain D] [--epoch E]
//              [--time-scale X] [--duration S] [--start-delay T]
//              [--seed S] [--method NAME] [--speed V] [--state-rate HZ]
//              [--linger S] [--loopback] [--report FILE] [--log-level L]
// It builds the trial's world from seed + K (every node of a trial builds the
// same world), simulates its own drone (perfect tracking of the trajectory
// its planner hands over, as the in-process runner) and its own depth camera
// into its own map, plans with vcore::agent::Agent, and exchanges messages
// with the other drones ONLY over DDS (vcore::dds::DdsTransport). It
// publishes its StateMsg at --state-rate Hz of the shared clock.
//
// Shared clock: t = (wall time - epoch) * time_scale [s], epoch in seconds
// since the Unix epoch given by the launcher, so every node agrees. Before
// t = max(0, start_delay) the node has no DDS participant (a late node joins
// at the current shared time, resting at its start until then).
// Stops when the agent has arrived (then keeps publishing its state for
// --linger wall seconds), at the scenario's time_limit, after --duration wall
// seconds, or on SIGTERM / SIGINT.
// Late steps: a step (sense, receive, plan) takes wall time, more on a busy
// computer. The node plans for the moment the result will be flown: it
// passes the agent now + lead, lead = 1.5 x the slowest of the last 20
// steps' wall latencies (capped at --max-lead shared seconds), and keeps
// flying the previous trajectory until the new one starts, so a late result
// never makes the drone jump. A step later than --max-lead is counted
// (late_steps in the report) and its trajectory starts where the drone is.
// Exit status: 0 arrived, 3 stopped at the time limit or duration cap,
// 4 stopped by a signal, 2 bad input, 1 internal error.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/core/log.hpp"
#include "vcore/dds/dds_transport.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/solution.hpp"
#include "vcore/sim/world.hpp"

namespace {

constexpr int kExitArrived = 0;
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitTimeLimit = 3;
constexpr int kExitSignal = 4;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// Sleep until the wall time `unix_t` (or a stop request), in slices.
void sleep_until_unix(double unix_t) {
  for (;;) {
    const double d = unix_t - unix_now();
    if (d <= 0.0 || g_stop) return;
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(d, 0.05)));
  }
}

vcore::State state_on(const vcore::spline::UniformBSpline& s, double t) {
  if (t >= s.end_time()) return vcore::State{s.position(s.end_time()), vcore::Vec3::Zero(), vcore::Vec3::Zero()};
  if (t < s.start_time()) t = s.start_time();
  return vcore::State{s.position(t), s.velocity(t), s.acceleration(t)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vcore-node: one drone of a vcore swarm over Cyclone DDS"};
  std::string scenario_path, method, report_path, log_level = "off";
  int id = -1, trial = 0, domain = 0;
  double epoch = 0.0, time_scale = 1.0, duration = 0.0, start_delay = 0.0, speed = 0.0;
  double state_rate = 20.0, linger = 1.0, max_lead = 0.2;
  std::uint64_t seed = 0;
  bool loopback = false;
  app.add_option("scenario", scenario_path, "scenario YAML file")->required();
  app.add_option("--id", id, "this drone's index in the swarm")->required();
  app.add_option("--trial", trial, "trial index k (world seed = seed + k)");
  app.add_option("--domain", domain, "DDS domain id (0..230)");
  CLI::Option* o_epoch = app.add_option("--epoch", epoch, "shared clock origin [s since the Unix epoch] (default: now)");
  app.add_option("--time-scale", time_scale, "simulated seconds per wall second (1 = real time)")
      ->check(CLI::PositiveNumber);
  app.add_option("--duration", duration, "stop after this many wall seconds (0 = no cap)");
  app.add_option("--start-delay", start_delay, "join at this shared time [s] (late-join tests)");
  CLI::Option* o_seed = app.add_option("--seed", seed, "override the scenario's base seed");
  CLI::Option* o_method = app.add_option("--method", method, "override the method");
  CLI::Option* o_speed = app.add_option("--speed", speed, "override every drone's and the core's speed [m/s]");
  app.add_option("--state-rate", state_rate, "StateMsg rate [Hz of the shared clock]")->check(CLI::PositiveNumber);
  app.add_option("--max-lead", max_lead, "largest planning lead time for late steps [shared s]")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--linger", linger, "after arriving, keep publishing the state this long [wall s]");
  app.add_flag("--loopback", loopback, "pin Cyclone DDS to the loopback interface (else CYCLONEDDS_URI)");
  app.add_option("--report", report_path, "write a JSON report (outcome, replans, messages) here at exit");
  app.add_option("--log-level", log_level, "planner log to stderr: off, error, warn, info, debug")
      ->check(CLI::IsMember({"off", "error", "warn", "info", "debug"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  const std::string tag = "vcore-node[" + std::to_string(id) + "]";
  if (log_level != "off") {
    const vcore::LogLevel lv = log_level == "debug"  ? vcore::LogLevel::kDebug
                               : log_level == "info" ? vcore::LogLevel::kInfo
                               : log_level == "warn" ? vcore::LogLevel::kWarn
                                                     : vcore::LogLevel::kError;
    vcore::set_log_sink([tag](vcore::LogLevel l, const std::string& m) {
      std::cerr << tag << " [" << vcore::to_string(l) << "] " << m << "\n";
    }, lv);
  }

  vcore::sim::Scenario sc;
  try {
    sc = vcore::sim::load_scenario(scenario_path);
    vcore::sim::Overrides ov;
    if (*o_seed) ov.seed = seed;
    if (*o_method) ov.method = method;
    if (*o_speed) ov.speed = speed;
    vcore::sim::apply_overrides(sc, ov);
    if (!vcore::sim::is_method(sc.method)) sc.fail("method", "unknown method '" + sc.method + "'");
    if (id < 0 || id >= sc.swarm.size())
      throw vcore::sim::ScenarioError("<command line>", 0, "--id",
                                      "must be in [0, " + std::to_string(sc.swarm.size()) + ")");
  } catch (const std::exception& e) {
    std::cerr << tag << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  if (sc.sensor.detect_drones && id == 0) {
    // A node sees only the world: the other drones' true states live in
    // their own processes. Said once per flight, not silently dropped.
    std::cerr << tag << ": warning: sensor.detect_drones is not modelled over DDS (a node's camera sees the "
                 "world only); the drones know of each other by radio\n";
  }
  if (!*o_epoch) epoch = unix_now();

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  std::string outcome = "error";
  int exit_code = kExitInternal;
  std::vector<double> replan_ms;
  int core_replans = 0;
  std::vector<vcore::sim::SolutionStep> solution_steps;
  std::vector<std::uint64_t> trajectories_from(sc.swarm.size(), 0);
  std::uint64_t states_published = 0, messages_published = 0, late_steps_total = 0;
  nlohmann::json received = nlohmann::json::object();  // refusals by layer and reason
  nlohmann::json counters = nlohmann::json::object();  // AgentStats by results.json name
  std::uint64_t plan_failures = 0;
  double max_step_latency = 0.0;
  double end_time = vcore::sim::kNaN, join_time = vcore::sim::kNaN;
  vcore::Vec3 final_position = sc.swarm.start[id];
  std::string error_text;
  try {
    const int n = sc.swarm.size();
    const std::uint64_t trial_seed = sc.seed + static_cast<std::uint64_t>(trial);
    const vcore::sim::World world = vcore::sim::build_world(sc, trial_seed);
    const vcore::sim::SimMapConfig mc;
    vcore::map::VoxelGrid map(vcore::sim::drone_map_config(sc, mc));
    vcore::sim::DepthCamera cam(vcore::sim::DepthCameraConfig::from(sc.sensor, mc.resolution));
    vcore::agent::Agent agent(vcore::sim::agent_config(sc, id), id, map);

    auto now_sim = [&] { return (unix_now() - epoch) * time_scale; };
    const double wall_start = unix_now();
    // Join: no participant before the shared clock reaches max(0, start_delay).
    sleep_until_unix(epoch + std::max(0.0, start_delay) / time_scale);

    vcore::dds::DdsConfig dc;
    dc.domain_id = domain;
    dc.self_id = id;
    dc.limits.num_drones = n;
    if (loopback) dc.cyclone_config = vcore::dds::kLoopbackConfig;
    vcore::dds::DdsTransport transport(dc);

    vcore::State state;
    state.position = sc.swarm.start[id];
    const vcore::Vec3 d0 = sc.swarm.goals[id] - sc.swarm.start[id];
    double yaw = std::atan2(d0.y(), d0.x());
    std::optional<vcore::spline::UniformBSpline> exec, prev_exec;  // prev: flown until exec starts
    std::deque<double> step_latency;  // shared seconds, the last 20 steps
    double lead = 0.0, max_latency = 0.0;
    std::uint64_t late_steps = 0;
    const double dt = sc.sim.dt;
    const double lag = sc.sim.tracking_lag;
    const double state_period = 1.0 / state_rate;
    std::vector<vcore::comm::Message> inbox;
    std::uint8_t status = 0;
    double t = now_sim();
    join_time = t;
    double next_sense = t, next_state = t, last_t = t;
    double arrived_wall = -1.0;

    auto publish_state = [&](double at) {
      vcore::comm::StateMsg sm;
      sm.sender = id;
      sm.time = at;
      sm.state = state;
      sm.status = status;
      transport.publish(sm);
      ++states_published;
    };

    for (;;) {
      t = now_sim();
      if (g_stop) {
        outcome = "signal";
        exit_code = kExitSignal;
        break;
      }
      if (arrived_wall >= 0.0) {  // arrived: keep the state visible for a while
        inbox.clear();
        transport.receive(inbox);
        if (t >= next_state) {
          publish_state(t);
          next_state = std::max(next_state + state_period, t);
        }
        if (unix_now() - arrived_wall >= linger) break;
        std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.01, state_period / time_scale)));
        continue;
      }
      if (t >= sc.time_limit || (duration > 0.0 && unix_now() - wall_start >= duration)) {
        publish_state(t);
        outcome = "time_limit";
        exit_code = kExitTimeLimit;
        break;
      }
      // The drone's motion since the last iteration (perfect tracking, or the
      // runner's first-order lag).
      // What the drone flies at time u: the previous trajectory until the
      // new one starts.
      auto flown = [&](double u) {
        return (prev_exec && u < exec->start_time()) ? state_on(*prev_exec, u) : state_on(*exec, u);
      };
      if (exec) {
        const vcore::State ref = flown(t);
        if (lag > 0.0 && t > last_t) {
          const double h = t - last_t;
          const double a = 1.0 - std::exp(-h / lag);
          vcore::State next;
          next.position = state.position + a * (ref.position - state.position);
          next.velocity = (next.position - state.position) / h;
          next.acceleration = (next.velocity - state.velocity) / h;
          state = next;
        } else if (lag <= 0.0) {
          state = ref;
        }
      }
      last_t = t;
      // Sensing: our own camera into our own map.
      if (t + 1e-9 >= next_sense) {
        yaw = vcore::sim::camera_yaw(state.velocity, yaw);
        cam.sense(world, state.position, yaw, map);
        next_sense = std::max(next_sense + cam.period(), t);
      }
      // Messages in, odometry, plan, messages out.
      // The clock again after sensing (it takes wall time): messages are
      // taken, and the step is logged, at the time they are read.
      const double t_rx = now_sim();
      inbox.clear();
      transport.receive(inbox);
      for (const auto& m : inbox) {
        if (const auto* tm = std::get_if<vcore::comm::TrajectoryMsg>(&m))
          if (tm->sender >= 0 && tm->sender < n) ++trajectories_from[tm->sender];
        agent.on_message(m, t_rx);
      }
      // Plan for when the result will be flown (see the file comment).
      const double t_plan = t_rx + lead;
      const vcore::State predicted = (exec && lag <= 0.0) ? flown(t_plan) : state;
      agent.on_odometry(predicted, t_plan);
      vcore::agent::StepResult r = agent.step(t_plan);
      const double latency = now_sim() - t;
      max_latency = std::max(max_latency, latency);
      if (latency > max_lead) ++late_steps;
      step_latency.push_back(latency);
      if (step_latency.size() > 20) step_latency.pop_front();
      lead = std::min(max_lead, 1.5 * *std::max_element(step_latency.begin(), step_latency.end()));
      status = static_cast<std::uint8_t>(r.status);
      if (r.replanned) replan_ms.push_back(r.timings.plan_ms);
      if (r.core_replanned) ++core_replans;
      if (auto ss = vcore::sim::SolutionStep::of(t_rx, agent, r); ss.relevant()) solution_steps.push_back(std::move(ss));
      if (r.trajectory) {
        // The one being flown stays until the new one starts (a trajectory
        // that has not started yet is simply replaced).
        if (!(exec && prev_exec && t < exec->start_time())) prev_exec = std::move(exec);
        exec = std::move(r.trajectory);
        if (lag <= 0.0 && !(prev_exec && t < exec->start_time())) state = state_on(*exec, t);
      }
      for (const auto& m : r.outbox) {
        transport.publish(m);
        ++messages_published;
      }
      if (agent.arrived()) {
        status = static_cast<std::uint8_t>(vcore::agent::AgentStatus::kArrived);
        state.velocity.setZero();
        state.acceleration.setZero();
        arrived_wall = unix_now();
        end_time = t;
        outcome = "arrived";
        exit_code = kExitArrived;
        publish_state(t);
        next_state = t + state_period;
        continue;
      }
      if (t >= next_state) {
        publish_state(t);
        next_state = std::max(next_state + state_period, t);
      }
      // Next tick: one sim step later on the shared clock (no wait when behind).
      const double tick = std::min(t + dt, next_state);
      sleep_until_unix(epoch + tick / time_scale);
    }
    if (std::isnan(end_time)) end_time = t;
    max_step_latency = max_latency;
    late_steps_total = late_steps;
    // What arrived and what was refused, by the transport (wire format,
    // validation) and by the agent (validation again, stale versions).
    auto counts = [](const vcore::comm::MessageStats& ms) {
      nlohmann::json c;
      c["accepted"] = ms.total_accepted();
      c["refused"] = ms.total_refused();
      for (std::size_t k = 1; k < vcore::comm::kNumRejections; ++k) {
        const auto why = static_cast<vcore::comm::Rejection>(k);
        if (ms.refused(why) > 0) c[std::string("refused.") + vcore::comm::to_string(why)] = ms.refused(why);
      }
      return c;
    };
    received["transport"] = counts(transport.stats());
    received["agent"] = counts(agent.message_stats());
    const vcore::agent::AgentStats& as = agent.stats();
    received["delivery"] = {{"trajectory_resends", as.trajectory_resends}, {"core_resends", as.core_resends},
                            {"core_relays", as.core_relays},           {"core_timeouts", as.core_timeouts},
                            {"neighbours_stale", as.neighbours_stale}, {"neighbours_lost", as.neighbours_lost},
                            {"stamps_ahead", as.stamps_ahead}};
    // Every AgentStats counter results.json reports, and the failed replans.
    for (const auto& c : vcore::agent::reported_agent_counters()) counters[c.name] = as.*c.field;
    plan_failures = as.plan_failures;
    final_position = state.position;
  } catch (const std::exception& e) {
    error_text = e.what();
    std::cerr << tag << ": error: " << e.what() << "\n";
    outcome = "error";
    exit_code = kExitInternal;
  }

  if (!report_path.empty()) {
    nlohmann::json j;
    j["id"] = id;
    j["trial"] = trial;
    j["outcome"] = outcome;
    j["exit_code"] = exit_code;
    j["join_time"] = std::isfinite(join_time) ? nlohmann::json(join_time) : nlohmann::json(nullptr);
    j["end_time"] = std::isfinite(end_time) ? nlohmann::json(end_time) : nlohmann::json(nullptr);
    j["final_position"] = {final_position.x(), final_position.y(), final_position.z()};
    j["replan_ms"] = replan_ms;
    j["core_replans"] = core_replans;
    // The launcher merges these into solution_ms (vcore/sim/solution.hpp).
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& ss : solution_steps)
      steps.push_back({{"t", ss.time}, {"declared", ss.large_obstacle_declared}, {"core_replanned", ss.core_replanned},
                       {"on_new_core", ss.replanned_on_new_core}, {"core_version", ss.core_version}, {"core_issuer", ss.core_issuer},
                       {"search_ms", ss.search_ms}, {"alas_ms", ss.alas_ms}, {"plan_ms", ss.plan_ms},
                       {"search_wall_ms", ss.search_wall_ms}, {"alas_wall_ms", ss.alas_wall_ms}, {"plan_wall_ms", ss.plan_wall_ms},
                       {"activations_to", ss.activations_to}});
    j["solution_steps"] = steps;
    j["trajectories_from"] = trajectories_from;
    j["states_published"] = states_published;
    j["messages_published"] = messages_published;
    j["max_step_latency_s"] = max_step_latency;
    j["late_steps"] = late_steps_total;
    j["messages"] = received;
    j["counters"] = counters;
    j["plan_failures"] = plan_failures;
    if (!error_text.empty()) j["error"] = error_text;
    std::ofstream f(report_path + ".tmp");
    f << j.dump(1) << "\n";
    f.close();
    std::rename((report_path + ".tmp").c_str(), report_path.c_str());
  }
  return exit_code;
}
