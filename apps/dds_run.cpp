#include "dds_run.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "vcore/agent/agent.hpp"
#include "vcore/core/error.hpp"
#include "vcore/dds/dds_transport.hpp"
#include "vcore/sim/solution.hpp"
#include "vcore/sim/state_recorder.hpp"

namespace vcore_app {

namespace {

std::atomic<bool> g_stop_run{false};

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

struct Child {
  pid_t pid = -1;
  bool running = false;
  int status = 0;  // waitpid status once exited
};

/// fork + exec with stdout/stderr into `log`; the child dies with us (PDEATHSIG).
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw vcore::Error("fork failed: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

void reap(Child& c) {
  if (!c.running) return;
  int st = 0;
  const pid_t r = waitpid(c.pid, &st, WNOHANG);
  if (r == c.pid) {
    c.running = false;
    c.status = st;
  }
}

/// SIGTERM every running child, wait up to `grace_s`, then SIGKILL.
void stop_all(std::vector<Child>& children, double grace_s) {
  for (auto& c : children)
    if (c.running) kill(c.pid, SIGTERM);
  const double until = unix_now() + grace_s;
  for (;;) {
    bool any = false;
    for (auto& c : children) {
      reap(c);
      any = any || c.running;
    }
    if (!any) return;
    if (unix_now() >= until) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (auto& c : children)
    if (c.running) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &c.status, 0);
      c.running = false;
    }
}

}  // namespace

void request_stop() noexcept { g_stop_run = true; }

std::vector<vcore::sim::TrialMetrics> run_trials_dds(const vcore::sim::Scenario& sc, const DdsRunOptions& opt,
                                                     std::vector<NodeOutcome>& nodes) {
  namespace fs = std::filesystem;
  const int n = sc.swarm.size();
  if (opt.time_scale <= 0.0) throw vcore::ConfigError("--time-scale", "must be > 0");
  if (!fs::exists(opt.node_binary)) throw vcore::Error("vcore-node not found at " + opt.node_binary);
  fs::create_directories(opt.work_dir);
  std::vector<vcore::sim::TrialMetrics> out;
  for (int k = 0; k < sc.trials && !g_stop_run; ++k) {
    const double epoch = unix_now() + opt.startup_s;
    auto sim_now = [&] { return (unix_now() - epoch) * opt.time_scale; };
    std::vector<double> join(n, 0.0);
    for (const auto& [d, t] : opt.late)
      if (d >= 0 && d < n) join[d] = t;
    std::vector<Child> children(n);
    std::vector<std::string> reports(n);
    for (int i = 0; i < n; ++i) {
      const std::string base = opt.work_dir + "/trial" + std::to_string(k) + "-drone" + std::to_string(i);
      reports[i] = base + ".json";
      fs::remove(reports[i]);
      std::vector<std::string> args = {opt.node_binary, opt.scenario_path, "--id", std::to_string(i),
                                       "--trial", std::to_string(k), "--domain", std::to_string(opt.domain),
                                       "--epoch", num(epoch), "--time-scale", num(opt.time_scale),
                                       "--state-rate", num(opt.state_rate), "--report", reports[i],
                                       "--log-level", opt.log_level,
                                       // a node never outlives the trial's budget
                                       "--duration", num(sc.time_limit / opt.time_scale + join[i] / opt.time_scale + 10.0)};
      if (join[i] > 0.0) {
        args.push_back("--start-delay");
        args.push_back(num(join[i]));
      }
      if (opt.loopback) args.push_back("--loopback");
      for (const auto& f : opt.forward) args.push_back(f);
      children[i].pid = spawn(args, base + ".log");
      children[i].running = true;
    }

    vcore::sim::StateRecorder recorder(sc, k);
    std::vector<NodeOutcome> outcome(n);
    std::vector<double> last_seen(n, -1.0);
    std::vector<bool> arrived(n, false), lost(n, false), killed(n, false);
    try {
      vcore::dds::DdsConfig dc;
      dc.domain_id = opt.domain;
      dc.self_id = -1;  // monitor
      dc.limits.num_drones = n;
      if (opt.loopback) dc.cyclone_config = vcore::dds::kLoopbackConfig;
      vcore::dds::DdsTransport monitor(dc);
      std::vector<vcore::comm::Message> inbox;
      const double wall_cap = unix_now() + opt.startup_s + sc.time_limit / opt.time_scale + 15.0;
      const std::uint8_t kArrived = static_cast<std::uint8_t>(vcore::agent::AgentStatus::kArrived);
      for (;;) {
        const double wall = unix_now();
        const double t = sim_now();
        inbox.clear();
        monitor.receive(inbox);
        for (const auto& m : inbox) {
          if (const auto* c = std::get_if<vcore::comm::CoreTrajectoryMsg>(&m)) recorder.add_core(*c);
          const auto* s = std::get_if<vcore::comm::StateMsg>(&m);
          if (!s || s->sender < 0 || s->sender >= n || lost[s->sender]) continue;
          if (recorder.add(*s)) ++outcome[s->sender].states_received;
          last_seen[s->sender] = wall;
          if (s->status == kArrived) arrived[s->sender] = true;
        }
        for (int i = 0; i < n; ++i) {
          reap(children[i]);
          if (lost[i] || arrived[i] || t >= sc.time_limit) continue;  // at the limit nodes stop by themselves
          const double last_t = recorder.last_time(i);
          std::string why;
          if (!children[i].running) {
            why = "drone " + std::to_string(i) + " lost";
          } else if (last_seen[i] >= 0.0 && wall - last_seen[i] > opt.lost_after_s) {
            why = "drone " + std::to_string(i) + " lost";
          } else if (last_seen[i] < 0.0 && t > join[i] + opt.lost_after_s * opt.time_scale) {
            why = "drone " + std::to_string(i) + " lost (never joined)";
          }
          if (!why.empty() && killed[i]) {
            // A fault we injected (--kill, or a `down` fault): exempt from
            // the goal condition (TrialRecord::faults), not a failure.
            lost[i] = true;
            outcome[i].lost = true;
          } else if (!why.empty()) {
            lost[i] = true;
            outcome[i].lost = true;
            recorder.mark_lost(i, std::isfinite(last_t) ? last_t : std::max(0.0, join[i]), why);
            if (!opt.quiet) std::cerr << "vcore-sim: trial " << k << ": " << why << " at t = " << t << " s\n";
          }
        }
        for (const auto& [d, tk] : opt.kills)
          if (d >= 0 && d < n && !killed[d] && t >= tk && children[d].running) {
            kill(children[d].pid, SIGKILL);
            killed[d] = true;
            outcome[d].killed_by_us = true;
          }
        bool all_done = true;
        for (int i = 0; i < n; ++i) all_done = all_done && (arrived[i] || lost[i]);
        if (all_done || recorder.physical_failure() || t > sc.time_limit + 0.5 || wall > wall_cap || g_stop_run)
          break;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    } catch (...) {
      stop_all(children, 0.5);
      throw;
    }
    // Arrived nodes linger briefly and exit by themselves; stop the rest.
    const double linger_until = unix_now() + 3.0;
    for (;;) {
      bool any = false;
      for (int i = 0; i < n; ++i) {
        reap(children[i]);
        any = any || (children[i].running && arrived[i]);
      }
      if (!any || unix_now() > linger_until) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    stop_all(children, 3.0);

    std::vector<double> replan_ms;
    int core_replans = 0;
    long failed_replans = 0;
    // The nodes' agent counters summed by name, in the in-process order
    // (messages the agents accepted and refused, then AgentStats).
    vcore::sim::Counters counters;
    auto add_counter = [&counters](const std::string& name, std::uint64_t v) {
      auto it = std::find_if(counters.begin(), counters.end(), [&](const auto& c) { return c.first == name; });
      if (it == counters.end())
        counters.emplace_back(name, v);
      else
        it->second += v;
    };
    add_counter("accepted", 0);
    add_counter("refused", 0);
    std::vector<vcore::sim::SolutionStep> steps;  // every node's, merged below
    for (int i = 0; i < n; ++i) {
      NodeOutcome& o = outcome[i];
      o.trial = k;
      o.drone = i;
      const int st = children[i].status;
      o.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : (WIFSIGNALED(st) ? -WTERMSIG(st) : -1);
      std::ifstream f(reports[i]);
      if (f) {
        try {
          const nlohmann::json j = nlohmann::json::parse(f);
          o.outcome = j.value("outcome", std::string("unknown"));
          for (double v : j.value("replan_ms", std::vector<double>{})) replan_ms.push_back(v);
          core_replans += j.value("core_replans", 0);
          o.trajectories_from = j.value("trajectories_from", std::vector<unsigned long long>{});
          o.max_step_latency_s = j.value("max_step_latency_s", 0.0);
          o.late_steps = j.value("late_steps", 0ull);
          if (j.contains("messages")) {
            o.messages_json = j["messages"].dump();
            if (j["messages"].contains("agent"))
              for (const auto& [name, v] : j["messages"]["agent"].items())
                if (v.is_number_unsigned()) add_counter(name, v.get<std::uint64_t>());
          }
          for (const auto& c : vcore::agent::reported_agent_counters())
            if (j.contains("counters") && j["counters"].contains(c.name))
              add_counter(c.name, j["counters"][c.name].get<std::uint64_t>());
          failed_replans += j.value("plan_failures", 0L);
          for (const auto& e : j.value("solution_steps", nlohmann::json::array())) {
            vcore::sim::SolutionStep ss;
            ss.drone = i;
            ss.time = e.at("t").get<double>();
            ss.large_obstacle_declared = e.at("declared").get<bool>();
            ss.core_replanned = e.at("core_replanned").get<bool>();
            ss.replanned_on_new_core = e.at("on_new_core").get<bool>();
            ss.core_version = e.at("core_version").get<std::uint32_t>();
            ss.core_issuer = e.value("core_issuer", -1);
            ss.search_ms = e.at("search_ms").get<double>();
            ss.alas_ms = e.at("alas_ms").get<double>();
            ss.plan_ms = e.at("plan_ms").get<double>();
            ss.search_wall_ms = e.value("search_wall_ms", ss.search_ms);
            ss.alas_wall_ms = e.value("alas_wall_ms", ss.alas_ms);
            ss.plan_wall_ms = e.value("plan_wall_ms", ss.plan_ms);
            ss.activations_to = e.value("activations_to", std::vector<vcore::DroneId>{});
            steps.push_back(ss);
          }
        } catch (const std::exception&) {
          o.outcome = "bad_report";
        }
      } else {
        o.outcome = o.killed_by_us ? "killed" : "crashed";
      }
      nodes.push_back(o);
    }
    // solution_ms from the nodes' step logs in shared-clock order (the
    // latency is then the real message latency over DDS).
    std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
    vcore::sim::SolutionTracker solutions(n);
    for (const auto& ss : steps) solutions.add(ss);
    vcore::sim::TrialRecord rec = recorder.finish(std::move(replan_ms), core_replans);
    rec.counters = std::move(counters);
    rec.failed_replans = static_cast<int>(failed_replans);
    for (const auto& [d, tk] : opt.kills)
      if (d >= 0 && d < n) rec.faults.push_back(vcore::sim::TrialFault{d, tk, "down"});
    rec.solution_ms = solutions.solution_ms();
    rec.solution_chain_ms = solutions.chain_ms();
    rec.solution_wall_ms = solutions.solution_wall_ms();
    rec.solution_latency_s = solutions.latency_s();
    out.push_back(vcore::sim::compute_metrics(rec));
  }
  return out;
}

std::string nodes_json(const std::vector<NodeOutcome>& nodes) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& o : nodes) {
    nlohmann::json j;
    j["trial"] = o.trial;
    j["drone"] = o.drone;
    j["outcome"] = o.outcome;
    j["exit_code"] = o.exit_code;
    j["lost"] = o.lost;
    j["killed_by_fault_injection"] = o.killed_by_us;
    j["trajectories_from"] = o.trajectories_from;
    j["states_received"] = o.states_received;
    j["max_step_latency_s"] = o.max_step_latency_s;
    j["late_steps"] = o.late_steps;
    j["messages"] = nlohmann::json::parse(o.messages_json, nullptr, false);
    a.push_back(j);
  }
  return a.dump(1) + "\n";
}

}  // namespace vcore_app
