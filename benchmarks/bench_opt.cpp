// Benchmarks of module opt.
//  BM_Replan/<solver>: one replan (front end + optimization) on the
//    requests a drone issues while flying through the 30 seeded E3 forests of
//    tests/opt/test_forest_flight.cpp (recorded once with the default
//    planner, so both solvers see identical requests). Counters: median,
//    p90, p99, worst (wall and thread CPU time), the planner's CPU split
//    (initial guess / optimizer / checks, median and p99), share of safe
//    plans, median cost, the work counted (median, p99) and CPU time per
//    unit of work (p10, median, p90: the work budget's calibration).
//  BM_Optimizer/<solver>/<N>: minimize() alone on a fixed problem with N
//    control points (J_s + J_d + J_c anchors + terminal).
//  BM_AStar: the front end's search around one trunk (an analytic map).
//  BM_AStarGrid: the same in a VoxelGrid, as the planner searches it.
//  BM_FirstConflict/<N> and BM_FirstConflictEveryNeighbour/<N>: the
//    agent's 20 Hz drone-drone check (1.5 s ahead at 0.05 s steps, 0.6 m)
//    of one drone of an N-drone grid (2 m apart, flying in parallel)
//    against the other N - 1: opt::first_conflict (neighbours culled by
//    their control-point boxes) and the definition (every neighbour at
//    every sample) on the same input; no conflict, so every sample is
//    checked.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>

#include "../tests/opt/forest.hpp"
#include "vcore/opt.hpp"

using namespace vcore;
using namespace vcore::opt;

namespace {

double thread_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Recorded {
  PlanRequest request;
  std::optional<spline::UniformBSpline> previous;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, q * (v.size() - 1) + 0.5))];
}

void BM_Replan(benchmark::State& state) {
  const SolverKind kind = static_cast<SolverKind>(state.range(0));
  std::vector<double> wall, cpu, cost, guess, solve, check, work, cpu_per_work;
  int safe = 0, approx = 0, failed = 0;
  double total_s = 0.0;
  for (auto _ : state) {
    for (unsigned seed = 1; seed <= 30; ++seed) {
      test::FlightConfig fc;
      const auto trunks = test::make_forest(seed, {fc.start, fc.goal});
      map::VoxelGrid grid(test::forest_grid_config());
      test::fill_grid(grid, trunks);
      std::vector<Recorded> recs;
      {
        LocalPlanner recorder;  // default config: the requests are solver-independent
        test::fly(trunks, grid, recorder, fc, [&](const PlanRequest& r) {
          Recorded x{r, std::nullopt};
          if (r.previous) x.previous = *r.previous;
          recs.push_back(std::move(x));
        });
      }
      PlannerConfig pc;
      pc.solver.kind = kind;
      LocalPlanner planner(pc);
      for (Recorded& x : recs) {
        x.request.previous = x.previous ? &*x.previous : nullptr;
        planner.plan(x.request);  // warm the buffers
        const double c0 = thread_cpu_ms();
        const auto w0 = std::chrono::steady_clock::now();
        const PlanResult r = planner.plan(x.request);
        const double w = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
        cpu.push_back(thread_cpu_ms() - c0);
        wall.push_back(w);
        total_s += w * 1e-3;
        cost.push_back(r.total_cost);
        guess.push_back(r.guess_ms);
        solve.push_back(r.solve_ms);
        check.push_back(r.check_ms);
        work.push_back(r.work_ms);
        if (r.work_ms > 0.0) cpu_per_work.push_back(cpu.back() / r.work_ms);
        if (r.status == PlanStatus::kSafe) ++safe;
        else if (r.status == PlanStatus::kApproximate) ++approx;
        else ++failed;
        benchmark::DoNotOptimize(r.trajectory);
      }
    }
    state.SetIterationTime(total_s);
  }
  const double n = static_cast<double>(wall.size());
  state.counters["plans"] = n;
  state.counters["median_ms"] = percentile(wall, 0.5);
  state.counters["p90_ms"] = percentile(wall, 0.9);
  state.counters["worst_ms"] = percentile(wall, 1.0);
  state.counters["cpu_median_ms"] = percentile(cpu, 0.5);
  state.counters["cpu_p90_ms"] = percentile(cpu, 0.9);
  state.counters["cpu_p99_ms"] = percentile(cpu, 0.99);
  // The planner's own split (steady clock): initial guesses, optimizer, checks.
  state.counters["guess_median_ms"] = percentile(guess, 0.5);
  state.counters["solve_median_ms"] = percentile(solve, 0.5);
  state.counters["check_median_ms"] = percentile(check, 0.5);
  state.counters["guess_p99_ms"] = percentile(guess, 0.99);
  state.counters["solve_p99_ms"] = percentile(solve, 0.99);
  state.counters["check_p99_ms"] = percentile(check, 0.99);
  state.counters["cpu_worst_ms"] = percentile(cpu, 1.0);
  // The work each plan counted (PlannerConfig::budget_clock = kWork counts
  // this instead of CPU time; src/opt/work_units.hpp) and how CPU time
  // compares with it plan by plan (1 on the calibration machine).
  state.counters["work_median_ms"] = percentile(work, 0.5);
  state.counters["work_p99_ms"] = percentile(work, 0.99);
  state.counters["cpu_per_work_p10"] = percentile(cpu_per_work, 0.1);
  state.counters["cpu_per_work_median"] = percentile(cpu_per_work, 0.5);
  state.counters["cpu_per_work_p90"] = percentile(cpu_per_work, 0.9);
  state.counters["safe_pct"] = 100.0 * safe / n;
  state.counters["approx_pct"] = 100.0 * approx / n;
  state.counters["failed_pct"] = 100.0 * failed / n;
  state.counters["median_cost"] = percentile(cost, 0.5);
  state.SetLabel(to_string(kind));
}
BENCHMARK(BM_Replan)
    ->Arg(static_cast<int>(SolverKind::kLBFGS))
    ->Arg(static_cast<int>(SolverKind::kLibLBFGS))
    ->Arg(static_cast<int>(SolverKind::kNLoptLBFGS))
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

void BM_Optimizer(benchmark::State& state) {
  const SolverKind kind = static_cast<SolverKind>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  // A line through a trunk-like anchor set, start at rest, goal ahead.
  ControlPoints q0(3, n);
  for (int i = 0; i < n; ++i) q0.col(i) = Vec3(0.45 * (i - 1), 0.0, 1.0);
  q0.col(0) = q0.col(1) = q0.col(2) = Vec3::Zero();
  SmoothnessCost smooth;
  FeasibilityCost feas(FeasibilityLimits{2.0, 3.0});
  ObstacleCost obs(0.5);
  obs.reset(n);
  for (int i = n / 3; i < n / 3 + 3 && i < n; ++i) obs.add_anchor(i, Anchor{q0.col(i) + Vec3(0, 0.3, 0), Vec3(0, -1, 0)});
  TerminalCost::Target tg;
  tg.position = q0.col(n - 1);
  TerminalCost term(tg);
  const std::vector<WeightedTerm> terms{{1.0, &smooth}, {0.1, &feas}, {0.5, &obs}, {10.0, &term}};
  SolverConfig sc;
  sc.kind = kind;
  Optimizer opt(sc);
  SolveResult last;
  for (auto _ : state) {
    ControlPoints q = q0;
    last = opt.minimize(q, 3, 0.3, 0.0, 3, 0, terms);
    benchmark::DoNotOptimize(q.data());
  }
  state.counters["cost"] = last.cost;
  state.counters["iterations"] = last.iterations;
  state.counters["evaluations"] = last.evaluations;
  state.SetLabel(std::string(to_string(kind)) + " " + to_string(last.status));
}
BENCHMARK(BM_Optimizer)
    ->ArgsProduct({{static_cast<int>(SolverKind::kLBFGS), static_cast<int>(SolverKind::kLibLBFGS),
                    static_cast<int>(SolverKind::kNLoptLBFGS)},
                   {12, 20, 40}})
    ->Unit(benchmark::kMicrosecond);

void BM_AStar(benchmark::State& state) {
  test::CylinderMap map({{3.0, 0.05, 0.4}}, Box3(Vec3(-5, -15, 0), Vec3(45, 15, 3)), 0.3);
  AStar astar;
  Vec3List path;
  for (auto _ : state) {
    benchmark::DoNotOptimize(astar.search(map, Vec3(1.5, 0, 1), Vec3(4.5, 0, 1), path));
  }
  state.counters["expansions"] = astar.last_expansions();
}
BENCHMARK(BM_AStar)->Unit(benchmark::kMicrosecond);

// The planner's case: the same trunk in a VoxelGrid of the search's
// resolution (read by index), the memo on and cleared before every search
// as LocalPlanner clears it at every plan.
void BM_AStarGrid(benchmark::State& state) {
  map::VoxelGrid grid(test::forest_grid_config(0.3));
  test::fill_grid(grid, {{3.0, 0.05, 0.4}});
  AStar astar;
  astar.set_memo(true);
  Vec3List path;
  for (auto _ : state) {
    astar.clear_memo();
    benchmark::DoNotOptimize(astar.search(grid, Vec3(1.5, 0, 1), Vec3(4.5, 0, 1), path));
  }
  state.counters["expansions"] = astar.last_expansions();
}
BENCHMARK(BM_AStarGrid)->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {
std::vector<Neighbour> grid_swarm(int n, spline::UniformBSpline& self) {
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  std::vector<Neighbour> nbs;
  for (int k = 0; k < n; ++k) {
    ControlPoints q(3, 20);
    const Vec3 start(-2.0 * (k / side), 2.0 * (k % side), 1.0);
    for (int i = 0; i < 20; ++i) q.col(i) = start + Vec3(0.45 * (i - 1), 0.05 * std::sin(0.7 * i + k), 0.0);
    spline::UniformBSpline s(q, 3, 0.3, 0.0);
    if (k == 0) self = s;
    else nbs.push_back(Neighbour{static_cast<DroneId>(k), s, 0.0});
  }
  return nbs;
}
}  // namespace

void BM_FirstConflict(benchmark::State& state) {
  spline::UniformBSpline self;
  const std::vector<Neighbour> nbs = grid_swarm(static_cast<int>(state.range(0)), self);
  for (auto _ : state) benchmark::DoNotOptimize(first_conflict(self, nbs, 1.0, 2.5, 0.05, 0.6));
}
BENCHMARK(BM_FirstConflict)->Arg(4)->Arg(16)->Arg(64)->Unit(benchmark::kMicrosecond);

void BM_FirstConflictEveryNeighbour(benchmark::State& state) {
  spline::UniformBSpline self;
  const std::vector<Neighbour> nbs = grid_swarm(static_cast<int>(state.range(0)), self);
  for (auto _ : state)
    benchmark::DoNotOptimize(test::first_conflict_by_definition(self, nbs, 1.0, 2.5, 0.05, 0.6));
}
BENCHMARK(BM_FirstConflictEveryNeighbour)->Arg(4)->Arg(16)->Arg(64)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
