// Benchmarks of module formation: the cost terms J_v and the Laplacian
// baseline per evaluation, one speed-allocation check, and a core plan.
// Repetitions report median, spread and worst case (a planner runs against
// a deadline).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

#include "vcore/formation.hpp"

using namespace vcore;
using namespace vcore::formation;

namespace {

ControlPoints random_points(int n, unsigned seed, double scale) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Vec3(u(rng), u(rng), u(rng));
  return q;
}

spline::UniformBSpline line(const Vec3& p0, const Vec3& v, double t0, int segs, double dt) {
  ControlPoints q(3, segs + 3);
  for (int i = 0; i < q.cols(); ++i) q.col(i) = p0 + v * ((i - 1) * dt);
  return spline::UniformBSpline(q, 3, dt, t0);
}

double worst(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

template <class B>
B* spread(B* b) {
  return b->Repetitions(5)->ReportAggregatesOnly(true)->ComputeStatistics("max", worst);
}

void BM_CorePenalty(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const spline::UniformBSpline core = line(Vec3::Zero(), Vec3(1, 0, 0), 0.0, 200, 0.6);
  const ControlPoints q = random_points(n, 1, 3.0);
  ControlPoints g = ControlPoints::Zero(3, n);
  CorePenalty term(CorePenaltyConfig{1.0, false}, &core);
  const opt::SplineView s{q, 3, 0.3, 0.0, 3};
  for (auto _ : st) {
    benchmark::DoNotOptimize(term.evaluate(s, g));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_CorePenalty)->Arg(25)->Arg(50)->Arg(100)->Apply([](auto* b) { spread(b); });

void BM_LaplacianFormation(benchmark::State& st) {
  const int drones = static_cast<int>(st.range(0));
  const int n = 25;
  Vec3List des;
  std::vector<spline::UniformBSpline> others;
  for (int j = 0; j < drones; ++j) {
    des.push_back(Vec3(0, 2.0 * j, 1) + Vec3(0.3 * (j % 3), 0, 0));
    others.push_back(line(des.back(), Vec3(1, 0, 0), 0.0, 40, 0.3));
  }
  LaplacianFormationCost term(des, 0);
  for (int j = 1; j < drones; ++j) term.set_trajectory(j, &others[static_cast<std::size_t>(j)]);
  const ControlPoints q = random_points(n, 2, 3.0);
  ControlPoints g = ControlPoints::Zero(3, n);
  const opt::SplineView s{q, 3, 0.3, 0.0, 3};
  for (auto _ : st) {
    benchmark::DoNotOptimize(term.evaluate(s, g));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_LaplacianFormation)->Arg(4)->Arg(7)->Arg(16)->Apply([](auto* b) { spread(b); });

void BM_AllocateSpeed(benchmark::State& st) {
  const spline::UniformBSpline core = line(Vec3::Zero(), Vec3(1, 0, 0), 0.0, 100, 0.6);
  const spline::UniformBSpline traj = line(Vec3(4, 2, 0), Vec3(0.7, 0, 0), 5.0, 25, 0.3);
  SpeedAllocationInput in;
  in.now = 5.0;
  in.trajectory = &traj;
  in.core = &core;
  in.offset = Vec3(0, 2, 0);
  in.v_max_nominal = 1.0;
  for (auto _ : st) benchmark::DoNotOptimize(allocate_speed(in));
}
BENCHMARK(BM_AllocateSpeed)->Apply([](auto* b) { spread(b); });

void BM_PlanCore(benchmark::State& st) {
  CoreConfig c;
  c.speed = static_cast<double>(st.range(0)) / 10.0;
  c.refine = st.range(1) != 0;
  CoreRequest req;
  req.start = Vec3(0, 0, 1);
  req.goal = Vec3(36, 0, 1);
  req.via = {Vec3(12, 4, 1)};
  for (auto _ : st) benchmark::DoNotOptimize(plan_core(req, c));
}
BENCHMARK(BM_PlanCore)
    ->Args({10, 0})
    ->Args({10, 1})
    ->Args({20, 1})
    ->Unit(benchmark::kMicrosecond)
    ->Apply([](auto* b) { spread(b); });

}  // namespace

BENCHMARK_MAIN();
