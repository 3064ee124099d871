// ALAS (paper section III-C) and the Hungarian solver over swarm sizes.
// Run: build/benchmarks/bench_assign --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true
// Aggregates: mean, median, stddev, cv and max (worst repetition).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

#include "vcore/assign.hpp"

using namespace vcore;

namespace {

Vec3List random_points(int n, unsigned seed, double scale) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  Vec3List pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

void BM_Alas(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Vec3List p = random_points(n, 42u + static_cast<unsigned>(n), 10.0);
  const Vec3List s = random_points(n, 4242u + static_cast<unsigned>(n), 3.0);
  assign::AlasConfig cfg;
  cfg.min_separation = 0.5;
  for (auto _ : state) {
    auto r = assign::alas(p, s, cfg);
    benchmark::DoNotOptimize(r.cost);
  }
  state.SetComplexityN(n);
}

void BM_HungarianReused(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::mt19937 rng(7u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = u(rng);
  assign::HungarianSolver solver;
  for (auto _ : state) {
    const auto& a = solver.solve(c);
    benchmark::DoNotOptimize(a.data());
  }
  state.SetComplexityN(n);
}

}  // namespace

BENCHMARK(BM_Alas)->RangeMultiplier(2)->Range(4, 128)->Unit(benchmark::kMicrosecond)
    ->ComputeStatistics("max", max_of);
BENCHMARK(BM_HungarianReused)->RangeMultiplier(2)->Range(4, 128)->Unit(benchmark::kMicrosecond)
    ->ComputeStatistics("max", max_of);
BENCHMARK_MAIN();
