// Large-obstacle detection (paper section III-A, Alg. 1) on a 0.1 m VoxelGrid.
// Run: build/benchmarks/bench_obstacle --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true
// Scenes: a clear core (walk only), a wall of width W across the core
// (flood fill + PCA + end slabs), a 40 m wall cut by the flood-fill radius,
// and the boundary search's local step.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "vcore/map/voxel_grid.hpp"
#include "vcore/obstacle.hpp"

using namespace vcore;
using map::CellState;

namespace {

double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

/// A wall along x at y = 3 of width `w` (w <= 0: none), seen in front only.
std::unique_ptr<map::VoxelGrid> scene(double w) {
  map::VoxelGridConfig cfg;
  cfg.bounds = Box3(Vec3(-25, -10, 0), Vec3(25, 15, 3));
  cfg.resolution = 0.1;
  auto g = std::make_unique<map::VoxelGrid>(cfg);
  const std::int64_t n = static_cast<std::int64_t>(g->dims().prod());
  for (std::int64_t i = 0; i < n; ++i) {
    const Vec3 c = g->center_of(i);
    const bool in_x = w > 0.0 && std::abs(c.x()) <= 0.5 * w;
    if (in_x && std::abs(c.y() - 3.0) <= 0.25) {
      g->set_occupied(c);
    } else if ((w <= 0.0 || std::abs(c.x()) <= 0.5 * w) && c.y() < 2.75) {
      g->set_free(c);
    }
  }
  return g;
}

spline::UniformBSpline core_line() {
  ControlPoints q(3, 14);
  for (int i = 0; i < 14; ++i) q.col(i) = Vec3(0.0, -3.0 + i, 1.0);
  return spline::UniformBSpline(q, 3, 1.0, 0.0);
}

void BM_DetectWall(benchmark::State& state) {
  const double w = static_cast<double>(state.range(0));
  const auto g = scene(w);
  const auto core = core_line();
  obstacle::LargeObstacleDetector det;
  obstacle::DetectionResult r;
  for (auto _ : state) {
    r = det.detect(*g, core, 0.0);
    benchmark::DoNotOptimize(r.obstacle.extent);
  }
  state.counters["large"] = r.status == obstacle::DetectionStatus::kLargeObstacle;
  state.counters["region_cells"] = r.obstacle.region_cells;
  state.counters["frontiers"] = r.obstacle.frontier_count;
}

void BM_BoundaryPoint(benchmark::State& state) {
  const auto g = scene(10.0);
  obstacle::LargeObstacleDetector det;
  for (auto _ : state) {
    auto b = det.find_boundary_point(*g, Vec3(4.5, 3.0, 1.0), Vec3(1, 0, 0));
    benchmark::DoNotOptimize(b.found);
  }
}

}  // namespace

// range(0) = wall width [m]; 0 = no wall (the walk over 11 m of core only).
BENCHMARK(BM_DetectWall)->Arg(0)->Arg(2)->Arg(8)->Arg(12)->Arg(17)->Arg(40)->Unit(benchmark::kMicrosecond)
    ->ComputeStatistics("max", max_of);
BENCHMARK(BM_BoundaryPoint)->Unit(benchmark::kMicrosecond)->ComputeStatistics("max", max_of);
BENCHMARK_MAIN();
