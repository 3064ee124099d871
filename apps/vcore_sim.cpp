// vcore-sim: runs the paper's experiments (command line and scenario format: docs/scenarios.md).
//   vcore-sim run SCENARIO.yaml [--trials N] [--seed S] [--method NAME]
//                               [--speed V] [--jobs J] [--threads T] [--out DIR] [--quiet]
//        [--transport inproc|dds] [--time-scale X] [--domain D]
//        [--kill I@T] [--late I@T]   (dds only: fault injection, late join)
//   vcore-sim list-methods
// Exit status: 0 when it ran, 2 for a bad scenario or flag, 1 for internal errors.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <mutex>
#include <thread>

#include "vcore/core/log.hpp"

#include "vcore/sim/results.hpp"
#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"

#include "replay.hpp"

#ifdef VCORE_HAVE_DDS
#include <csignal>
#include <fstream>

#include "dds_run.hpp"
#endif

#include "vcore_version.hpp"  // generated at build time (cmake/VcoreVersion.cmake)
#ifndef VCORE_VERSION_STRING
#define VCORE_VERSION_STRING "unknown"
#endif
#ifndef VCORE_PLOT_RELPATH
#define VCORE_PLOT_RELPATH "../share/vcore/plot_results.py"
#endif
#ifndef VCORE_REPLAY_RELPATH
#define VCORE_REPLAY_RELPATH "../share/vcore/replay.html"
#endif

namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 1;

void progress_bar(int done, int total, double elapsed_s) {
  const int width = 30;
  const int fill = total > 0 ? done * width / total : width;
  std::fprintf(stderr, "\r[%.*s%*s] %d/%d trials  %.1f s", fill, "##############################",
               width - fill, "", done, total, elapsed_s);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

/// Directory of this executable (/proc/self/exe), "." if it cannot be read.
std::filesystem::path exe_dir() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path(".") : p.parent_path();
}

/// The plotting step: $VCORE_PLOT_SCRIPT if set, else VCORE_PLOT_RELPATH
/// relative to the executable (the same relative place in the build tree and
/// in an installed prefix, so a moved prefix still finds it).
std::filesystem::path plot_script() {
  if (const char* env = std::getenv("VCORE_PLOT_SCRIPT"); env && *env) return env;
  return (exe_dir() / VCORE_PLOT_RELPATH).lexically_normal();
}

#ifdef VCORE_HAVE_DDS
/// "I@T" -> (I, T); throws CLI::ValidationError.
std::pair<int, double> parse_at(const std::string& flag, const std::string& v) {
  const auto at = v.find('@');
  try {
    if (at == std::string::npos) throw std::invalid_argument("no @");
    return {std::stoi(v.substr(0, at)), std::stod(v.substr(at + 1))};
  } catch (const std::exception&) {
    throw CLI::ValidationError(flag, "expects DRONE@TIME, got '" + v + "'");
  }
}

std::string self_dir() { return exe_dir().string(); }

extern "C" void on_stop_signal(int) { vcore_app::request_stop(); }
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vcore-sim: virtual-core formation flight simulator"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(VCORE_VERSION_STRING));

  std::string scenario_path, method, out_dir;
  int trials = 0, jobs = 1, threads = 1;
  std::uint64_t seed = 0;
  double speed = 0.0;
  bool quiet = false, no_plots = false, no_replay = false;
  std::string log_level = "off";
  CLI::App* run = app.add_subcommand("run", "run the trials of a scenario");
  run->add_option("scenario", scenario_path, "scenario YAML file")->required();
  CLI::Option* o_trials = run->add_option("--trials", trials, "number of Monte-Carlo trials");
  CLI::Option* o_seed = run->add_option("--seed", seed, "base seed (trial k uses seed + k)");
  CLI::Option* o_method = run->add_option("--method", method, "method (see list-methods)");
  CLI::Option* o_speed = run->add_option("--speed", speed, "every drone's and the core's speed [m/s]");
  run->add_option("--jobs", jobs, "parallel trials")->check(CLI::PositiveNumber);
  run->add_option("--threads", threads, "threads within a trial (sense and plan the drones in parallel; same results)")
      ->check(CLI::PositiveNumber);
  run->add_option("--out", out_dir, "write results.json, summary.md and figures here");
  run->add_flag("--quiet", quiet, "no progress bar");
  run->add_flag("--no-plots", no_plots, "do not run the plotting step");
  run->add_flag("--no-replay", no_replay, "do not write replay.html");
  run->add_option("--log-level", log_level, "planner log to stderr: off, error, warn, info, debug")
      ->check(CLI::IsMember({"off", "error", "warn", "info", "debug"}));
  std::string transport = "inproc", node_binary;
  double time_scale = 1.0;
  int domain = -1;
  std::vector<std::string> kills, lates;
  run->add_option("--transport", transport, "inproc (one process, the bus) or dds (one vcore-node process per drone)")
      ->check(CLI::IsMember({"inproc", "dds"}));
  run->add_option("--time-scale", time_scale, "dds: simulated seconds per wall second (1 = real time)")
      ->check(CLI::PositiveNumber);
  run->add_option("--domain", domain, "dds: DDS domain id (default 100 + seed % 100)")->check(CLI::Range(0, 230));
  run->add_option("--kill", kills, "dds: SIGKILL drone I's node at shared time T (I@T, repeatable)");
  run->add_option("--late", lates, "dds: drone I's node joins at shared time T (I@T, repeatable)");
  run->add_option("--node", node_binary, "dds: path of vcore-node (default: next to vcore-sim)");
  CLI::App* list = app.add_subcommand("list-methods", "print the methods --method accepts");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }

  if (list->parsed()) {
    for (const auto& m : vcore::sim::methods()) std::cout << m.name << "  " << m.description << "\n";
    return 0;
  }

  if (log_level != "off") {
    const vcore::LogLevel lv = log_level == "debug"  ? vcore::LogLevel::kDebug
                               : log_level == "info" ? vcore::LogLevel::kInfo
                               : log_level == "warn" ? vcore::LogLevel::kWarn
                                                     : vcore::LogLevel::kError;
    static std::mutex log_mutex;
    vcore::set_log_sink(
        [](vcore::LogLevel l, const std::string& m) {
          std::lock_guard<std::mutex> lock(log_mutex);
          std::cerr << "[" << vcore::to_string(l) << "] " << m << "\n";
        },
        lv);
  }

  vcore::sim::Scenario sc;
  try {
    sc = vcore::sim::load_scenario(scenario_path);
    vcore::sim::Overrides ov;
    if (*o_trials) ov.trials = trials;
    if (*o_seed) ov.seed = seed;
    if (*o_method) ov.method = method;
    if (*o_speed) ov.speed = speed;
    vcore::sim::apply_overrides(sc, ov);
    if (!vcore::sim::is_method(sc.method)) {
      if (*o_method)
        throw vcore::sim::ScenarioError("<command line>", 0, "--method",
                                        "unknown method '" + sc.method + "' (see vcore-sim list-methods)");
      sc.fail("method", "unknown method '" + sc.method + "' (see vcore-sim list-methods)");
    }
  } catch (const vcore::sim::ScenarioError& e) {
    std::cerr << "vcore-sim: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "vcore-sim: " << scenario_path << ": " << e.what() << "\n";
    return kExitBadInput;
  }

  try {
    vcore::sim::RunOptions opt;
    opt.jobs = jobs;
    opt.threads = threads;
    const bool tty = !quiet && isatty(STDERR_FILENO) && transport == "inproc";
    const auto t0 = std::chrono::steady_clock::now();
    if (tty) {
      opt.on_progress = [&](int done, int total) {
        progress_bar(done, total,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      };
      progress_bar(0, sc.trials, 0.0);
    }
    std::vector<vcore::sim::TrialMetrics> results;
    if (transport == "dds") {
#ifdef VCORE_HAVE_DDS
      vcore_app::DdsRunOptions d;
      d.scenario_path = scenario_path;
      d.node_binary = node_binary.empty() ? self_dir() + "/vcore-node" : node_binary;
      d.work_dir = out_dir.empty() ? std::filesystem::temp_directory_path().string() + "/vcore-dds-" +
                                         std::to_string(getpid())
                                   : out_dir + "/nodes";
      d.domain = domain >= 0 ? domain : static_cast<int>(100 + sc.seed % 100);
      d.time_scale = time_scale;
      d.log_level = log_level;
      d.quiet = quiet;
      if (*o_seed) d.forward.insert(d.forward.end(), {"--seed", std::to_string(seed)});
      if (*o_method) d.forward.insert(d.forward.end(), {"--method", method});
      if (*o_speed) d.forward.insert(d.forward.end(), {"--speed", std::to_string(speed)});
      for (const auto& k : kills) d.kills.push_back(parse_at("--kill", k));
      // Over DDS a `down` fault is its node killed at that time; `silent`
      // and clock skew are simulated by the in-process bus only.
      for (std::size_t i = 0; i < sc.faults.size(); ++i) {
        const vcore::sim::FaultSpec& f = sc.faults[i];
        if (f.kind != vcore::sim::FaultSpec::Kind::kDown)
          sc.fail("faults[" + std::to_string(i) + "].kind",
                  "kind silent is simulated in-process only (--transport inproc); over DDS use down");
        d.kills.emplace_back(f.drone, f.at);
      }
      if (sc.comms.clock_skew_ms > 0)
        sc.fail("comms.clock_skew_ms", "clock skew is simulated in-process only (--transport inproc)");
      for (const auto& l : lates) d.late.push_back(parse_at("--late", l));
      std::signal(SIGINT, on_stop_signal);
      std::signal(SIGTERM, on_stop_signal);
      std::vector<vcore_app::NodeOutcome> nodes;
      results = vcore_app::run_trials_dds(sc, d, nodes);
      if (!out_dir.empty()) {
        std::filesystem::create_directories(out_dir);
        std::ofstream(out_dir + "/nodes.json") << vcore_app::nodes_json(nodes);
      }
      if (!quiet)
        for (const auto& nd : nodes)
          std::cout << "trial " << nd.trial << " drone " << nd.drone << ": " << nd.outcome << " (exit "
                    << nd.exit_code << (nd.lost ? ", lost" : "") << ")\n";
#else
      throw vcore::sim::ScenarioError("<command line>", 0, "--transport", "this build has no Cyclone DDS (vcore::dds)");
#endif
    } else {
      results = vcore::sim::run_trials(sc, opt);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const vcore::sim::Summary summary = vcore::sim::aggregate(results);
    std::cout << vcore::sim::format_summary_table({vcore::sim::SummaryRow{sc.name, summary}});
    if (!quiet) std::cout << "wall time " << wall << " s for " << sc.trials << " trial(s), " << jobs << " job(s)"
                           << (threads > 1 ? ", " + std::to_string(threads) + " threads each" : std::string()) << "\n";
    if (!out_dir.empty()) {
      vcore::sim::RunInfo info;
      info.scenario = sc.name;
      info.method = sc.method;
      info.version = VCORE_VERSION_STRING;
      info.trials = sc.trials;
      info.seed = sc.seed;
      info.speed = sc.core.speed;
      info.profile = sc.planner.profile;
      info.budget_clock = sc.planner.budget_clock;
      info.additions = sc.planner.additions;
      vcore::sim::write_results(out_dir, info, summary, results);
      if (!no_plots) {
        const std::filesystem::path script = plot_script();
        if (!std::filesystem::exists(script)) {
          std::cerr << "vcore-sim: no plotting step at " << script.string()
                    << " (set VCORE_PLOT_SCRIPT); results are written, figures are not\n";
        } else {
          const std::string cmd = "python3 '" + script.string() + "' '" + out_dir + "' >/dev/null 2>&1";
          if (std::system(cmd.c_str()) != 0)
            std::cerr << "vcore-sim: plotting step failed (" << script.string() << "); results are written\n";
        }
      }
      if (!no_replay) {
        // replay.html: the run in a browser (docs/scenarios.md, "replay.html").
        const std::filesystem::path tmpl = vcore_app::replay_template(exe_dir(), VCORE_REPLAY_RELPATH);
        if (!std::filesystem::exists(tmpl)) {
          std::cerr << "vcore-sim: no replay template at " << tmpl.string()
                    << " (set VCORE_REPLAY_TEMPLATE); replay.html is not written\n";
        } else {
          try {
            vcore_app::write_replay(out_dir, tmpl, sc.swarm.body_radius);
          } catch (const std::exception& e) {
            std::cerr << "vcore-sim: replay.html not written: " << e.what() << "\n";
          }
        }
      }
      if (!quiet) std::cout << "results in " << out_dir << "\n";
    }
  } catch (const vcore::sim::ScenarioError& e) {
    std::cerr << "vcore-sim: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "vcore-sim: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return 0;
}
