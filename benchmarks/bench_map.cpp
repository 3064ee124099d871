// Module map: query and insertion cost of VoxelGrid and OctoMapMap.
// Run: bench_map --benchmark_min_time=0.2  (each case repeats 5 times and
// reports mean / median / stddev / cv of the per-item time).
#include <benchmark/benchmark.h>

#include <memory>
#include <random>

#include "vcore/map.hpp"
#if __has_include("vcore/map/octomap_map.hpp")
#include "vcore/map/octomap_map.hpp"
#endif

using namespace vcore;
using namespace vcore::map;

namespace {

constexpr unsigned kSeed = 42;
constexpr int kBatch = 4096;

/// 40 x 40 x 3 m at `res` with random boxes (pillars) occupied, the rest free.
std::unique_ptr<VoxelGrid> make_grid(double res, double inflation) {
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(-20, -20, 0), Vec3(20, 20, 3));
  c.resolution = res;
  c.inflation = inflation;
  auto g = std::make_unique<VoxelGrid>(c);
  g->fill(CellState::kFree);
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> u(-19.0, 19.0);
  for (int k = 0; k < 200; ++k) {  // 200 trunks of 0.3 m diameter
    const Vec3 c0(u(rng), u(rng), 0.0);
    for (double z = 0.0; z < 3.0; z += res)
      for (double y = -0.15; y <= 0.15; y += res)
        for (double x = -0.15; x <= 0.15; x += res) g->set_occupied(c0 + Vec3(x, y, z));
  }
  return g;
}

Vec3List random_points(const Box3& b, unsigned seed) {
  std::mt19937 rng(seed);
  Vec3List pts;
  for (int i = 0; i < kBatch; ++i) {
    Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = std::uniform_real_distribution<double>(b.min()[a], b.max()[a])(rng);
    pts.push_back(p);
  }
  return pts;
}

/// Rays of `length` m from random points in `b`, random direction.
std::vector<std::pair<Vec3, Vec3>> random_rays(const Box3& b, double length, unsigned seed) {
  const Vec3List o = random_points(b, seed);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<std::pair<Vec3, Vec3>> rays;
  for (const Vec3& p : o) {
    Vec3 d(n(rng), n(rng), 0.3 * n(rng));
    rays.emplace_back(p, p + d.normalized() * length);
  }
  return rays;
}

void BM_VoxelGridState(benchmark::State& st) {
  const double inflation = st.range(0) / 100.0;
  auto g = make_grid(0.1, inflation);
  const Vec3List pts = random_points(Box3(Vec3(-20, -20, 0), Vec3(20, 20, 3)), kSeed);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(g->state(pts[i]));
    i = (i + 1) & (kBatch - 1);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_VoxelGridState)->Arg(0)->Arg(30)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_VoxelGridRaycast5m(benchmark::State& st) {
  auto g = make_grid(0.1, 0.3);
  const auto rays = random_rays(Box3(Vec3(-15, -15, 0.5), Vec3(15, 15, 2.5)), 5.0, kSeed);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(g->raycast(rays[i].first, rays[i].second, false));
    i = (i + 1) & (kBatch - 1);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_VoxelGridRaycast5m)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_VoxelGridInsertRay5m(benchmark::State& st) {
  // Depth rays into an unknown grid with inflation (each hit inflates a sphere).
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(-20, -20, 0), Vec3(20, 20, 3));
  c.resolution = 0.1;
  c.inflation = st.range(0) / 100.0;
  VoxelGrid g(c);
  const auto rays = random_rays(Box3(Vec3(-15, -15, 0.5), Vec3(15, 15, 2.5)), 5.0, kSeed);
  std::size_t i = 0;
  for (auto _ : st) {
    g.insert_ray(rays[i].first, rays[i].second, true);
    i = (i + 1) & (kBatch - 1);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_VoxelGridInsertRay5m)->Arg(0)->Arg(30)->Repetitions(5)->ReportAggregatesOnly(true);

#if __has_include("vcore/map/octomap_map.hpp")
void BM_OctoMapState(benchmark::State& st) {
  static std::shared_ptr<octomap::OcTree> tree =
      OctoMapMap::load(VCORE_DATA_DIR "/geb079.bt").tree_ptr();
  OctoMapMap m(tree, st.range(0) / 100.0);
  // Points in the corridor's neighbourhood (free, walls, unknown).
  const Vec3List pts = random_points(Box3(Vec3(-6, -2, 0), Vec3(29, 2, 2.6)), kSeed);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(m.state(pts[i]));
    i = (i + 1) & (kBatch - 1);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_OctoMapState)->Arg(0)->Arg(30)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_OctoMapRaycast5m(benchmark::State& st) {
  static std::shared_ptr<octomap::OcTree> tree =
      OctoMapMap::load(VCORE_DATA_DIR "/geb079.bt").tree_ptr();
  OctoMapMap m(tree, st.range(0) / 100.0);
  const auto rays = random_rays(Box3(Vec3(-5, -0.5, 0.5), Vec3(25, 0.5, 1.5)), 5.0, kSeed);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(m.raycast(rays[i].first, rays[i].second, true));
    i = (i + 1) & (kBatch - 1);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_OctoMapRaycast5m)->Arg(0)->Arg(30)->Repetitions(5)->ReportAggregatesOnly(true);
#endif

}  // namespace

BENCHMARK_MAIN();
