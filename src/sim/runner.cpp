#include "vcore/sim/runner.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include "vcore/agent/agent.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/bus.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/solution.hpp"
#include "vcore/sim/truth.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

const std::vector<MethodInfo>& methods() {
  static const std::vector<MethodInfo> m = {
      {"vcore", "the paper: virtual core penalty, dynamic speed allocation, large-obstacle search"},
      {"ego_swarm", "EGO-Swarm-style baseline: every drone to its own goal, reciprocal avoidance"},
      {"ego_formation", "EGO-formation-style baseline: normalized-Laplacian formation cost"},
  };
  return m;
}

bool is_method(const std::string& name) {
  for (const auto& m : methods())
    if (m.name == name) return true;
  return false;
}

namespace {

agent::FormationMode mode_of(const std::string& method) {
  if (method == "vcore") return agent::FormationMode::kVirtualCore;
  if (method == "ego_formation") return agent::FormationMode::kLaplacian;
  return agent::FormationMode::kNone;
}

PlotWorld plot_world(const World& w) {
  PlotWorld p;
  p.bounds_min = w.bounds().min();
  p.bounds_max = w.bounds().max();
  for (const auto& c : w.cylinders()) p.cylinders.push_back(PlotCylinder{c.center, c.radius, c.height});
  for (const auto& b : w.boxes()) p.boxes.push_back(PlotBox{b.center, b.size, b.yaw * 180.0 / M_PI});
  return p;
}

}  // namespace

agent::AgentConfig agent_config(const Scenario& sc, int i) {
  agent::AgentConfig ac;
  ac.mode = mode_of(sc.method);
  ac.num_drones = sc.swarm.size();
  ac.starts = sc.swarm.start;
  ac.goals = sc.swarm.goals;
  ac.max_speed = sc.swarm.max_speed.at(i);
  ac.max_acc = sc.swarm.max_acc;
  // docs/scenarios.md, "How the planner section maps onto AgentConfig".
  ac.core.speed = sc.core.speed;
  ac.radius_margin = sc.core.radius_margin;
  ac.planner.lambda_s = sc.planner.lambda.smooth;
  ac.planner.lambda_d = sc.planner.lambda.feasibility;
  ac.planner.lambda_c = sc.planner.lambda.collision;
  ac.planner.lambda_w = sc.planner.lambda.swarm;
  ac.lambda_core = sc.planner.lambda.core;
  ac.speed_allocation = sc.planner.speed_allocation;
  ac.speed_allocation_start = sc.planner.speed_allocation_start;
  ac.allocation.tau = sc.planner.deviation_tau;
  ac.allocation.check_horizon = sc.planner.check_horizon;
  ac.planner.time_budget_ms = sc.planner.time_budget_ms;
  ac.planner.budget_clock = sc.planner.budget_clock == "cpu" ? opt::BudgetClock::kCpuTime : opt::BudgetClock::kWork;
  ac.additions = agent::additions_for(sc.planner.profile == "paper" ? agent::Profile::kPaper : agent::Profile::kVcore);
  for (const auto& [name, on] : sc.planner.additions)
    for (const auto& sw : agent::addition_switches())
      if (name == sw.first) ac.additions.*(sw.second) = on;
  for (const auto& [name, v] : sc.planner.policy) agent::set_policy_field(ac.policy, name, v);  // validated by the scenario
  ac.large_obstacle_handling = sc.planner.large_obstacle_handling;
  ac.detector.large_threshold = sc.planner.large_obstacle_delta;
  return ac;
}

map::VoxelGridConfig drone_map_config(const Scenario& sc, const SimMapConfig& mc) {
  map::VoxelGridConfig gc;
  gc.bounds = sc.world.bounds;
  gc.resolution = mc.resolution;
  gc.inflation = sc.swarm.body_radius + mc.extra_inflation;
  return gc;
}

spline::UniformBSpline reference_core(const Scenario& sc) {
  const formation::FormationTemplate tmpl(sc.swarm.start, sc.swarm.goals,
                                          formation::FormationConfig{sc.core.radius_margin, std::nullopt});
  formation::CoreRequest req;
  req.start = tmpl.core_start();
  req.goal = tmpl.core_goal();
  req.start_time = 0.0;
  formation::CoreConfig cc;
  cc.speed = sc.core.speed;
  cc.max_acc = sc.swarm.max_acc;
  return formation::plan_core(req, cc).trajectory;
}

TrialRecord new_trial_record(const Scenario& sc, int trial, const World& world) {
  TrialRecord rec;
  rec.trial = trial;
  rec.seed = sc.seed + static_cast<std::uint64_t>(trial);
  rec.method = sc.method;
  rec.speed = sc.core.speed;
  rec.goals = sc.swarm.goals;
  rec.time_limit = sc.time_limit;
  rec.world = plot_world(world);
  rec.drones.resize(sc.swarm.size());
  const formation::FormationTemplate tmpl(sc.swarm.start, sc.swarm.goals,
                                          formation::FormationConfig{sc.core.radius_margin, std::nullopt});
  rec.reference_core = reference_core(sc);
  rec.formation_offsets = tmpl.offsets();
  return rec;
}

TrialRecord run_trial(const Scenario& sc, int trial, const SimMapConfig& mc) {
  return run_trial(sc, trial, SimulationOptions{mc, 1});
}

TrialRecord run_trial(const Scenario& sc, int trial, const SimulationOptions& so) {
  Simulation sim(sc, trial, so);
  while (sim.step()) {
  }
  return sim.finish();
}

std::vector<TrialMetrics> run_trials(const Scenario& sc, const RunOptions& opt) {
  if (!is_method(sc.method)) sc.fail("method", "unknown method '" + sc.method + "' (see vcore-sim list-methods)");
  if (opt.threads < 1) throw Error("RunOptions.threads: " + std::to_string(opt.threads) + " must be >= 1");
  const SimulationOptions so{opt.map, opt.threads};
  const int total = sc.trials;
  std::vector<TrialMetrics> out(total);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const int k = next.fetch_add(1);
      if (k >= total) return;
      try {
        out[k] = compute_metrics(run_trial(sc, k, so));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = total;
        return;
      }
      const int d = ++done;
      if (opt.on_progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        opt.on_progress(d, total);
      }
    }
  };
  const int jobs = std::max(1, std::min(opt.jobs, total));
  std::vector<std::thread> pool;
  for (int j = 1; j < jobs; ++j) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace vcore::sim
