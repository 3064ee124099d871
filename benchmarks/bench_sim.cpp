// Benchmarks of vcore::sim's hot parts: depth sensing of one frame and the
// collision truth of one simulation step, in the E3 forest (scenarios/e3-forest.yaml
// geometry, trial seed 1). Run with repetitions to see the spread:
//   bench_sim --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/simulation.hpp"
#include "vcore/sim/truth.hpp"
#include "vcore/sim/world.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {

Scenario e3() {
  return parse_scenario(R"(world:
  bounds: {min: [-5, -15, 0], max: [45, 15, 3]}
  generators:
    - type: forest
      region: {min: [4, -12], max: [32, 12]}
      count: 70
      radius: [0.25, 0.45]
      height: 3
      min_gap: 0.8
      keep_clear: 1.5
swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [36, 0, 0]
)",
                        "bench-e3.yaml");
}

/// A gently weaving path through the forest at 1.5 m/s sampled at `hz`.
Vec3 path_point(double t, double lane) {
  return Vec3(1.5 * t, lane + 0.8 * std::sin(0.4 * t), 1.0 + 0.2 * std::sin(0.7 * t));
}

// One camera frame of one drone flying along the path; the argument is the
// ray spacing in half cells (6 = the default of 3 cells) (consecutive frames:
// the map fills up as in a trial; it is reset when the drone reaches the goal).
void BM_SenseFrame(benchmark::State& state) {
  const Scenario s = e3();
  const World w = build_world(s, 1);
  map::VoxelGridConfig gc;
  gc.bounds = w.bounds();
  gc.resolution = 0.1;
  gc.inflation = 0.0;
  map::VoxelGrid grid(gc);
  DepthCameraConfig cc = DepthCameraConfig::from(s.sensor, gc.resolution);
  cc.ray_spacing_cells = state.range(0) / 2.0;
  DepthCamera cam(cc);
  int frame = 0;
  double yaw = 0.0;
  long rays = 0;
  for (auto _ : state) {
    const double t = frame / 15.0;
    const Vec3 p = path_point(t, 0.0);
    const Vec3 v = (path_point(t + 0.01, 0.0) - p) / 0.01;
    yaw = camera_yaw(v, yaw);
    rays += cam.sense(w, p, yaw, grid).rays;
    if (++frame > 24 * 15) {
      state.PauseTiming();
      grid.fill(map::CellState::kUnknown);
      frame = 0;
      state.ResumeTiming();
    }
  }
  state.counters["rays_per_frame"] = static_cast<double>(rays) / state.iterations();
}
BENCHMARK(BM_SenseFrame)->Arg(2)->Arg(4)->Arg(6)->Arg(8)->Unit(benchmark::kMicrosecond);

// Same with an inflated map (as a planner would configure it: 0.3 m).
void BM_SenseFrameInflated(benchmark::State& state) {
  const Scenario s = e3();
  const World w = build_world(s, 1);
  map::VoxelGridConfig gc;
  gc.bounds = w.bounds();
  gc.resolution = 0.1;
  gc.inflation = 0.3;
  map::VoxelGrid grid(gc);
  DepthCamera cam(DepthCameraConfig::from(s.sensor, gc.resolution));
  int frame = 0;
  double yaw = 0.0;
  for (auto _ : state) {
    const double t = frame / 15.0;
    const Vec3 p = path_point(t, 0.0);
    yaw = camera_yaw((path_point(t + 0.01, 0.0) - p) / 0.01, yaw);
    cam.sense(w, p, yaw, grid);
    if (++frame > 24 * 15) {
      state.PauseTiming();
      grid = map::VoxelGrid(gc);
      frame = 0;
      state.ResumeTiming();
    }
  }
}
BENCHMARK(BM_SenseFrameInflated)->Unit(benchmark::kMicrosecond);

// Truth of one 0.01 s step of one drone (a 1.5 cm capsule) along the path.
void BM_TruthStep(benchmark::State& state) {
  const Scenario s = e3();
  const World w = build_world(s, 1);
  const TruthChecker truth(w, 0.2);
  int step = 0;
  double sink = 0;
  for (auto _ : state) {
    const double t = 0.01 * step;
    const SegmentCheck c = truth.check_segment(path_point(t, 0.0), path_point(t + 0.01, 0.0));
    sink += c.min_clearance;
    if (++step > 2400) step = 0;
  }
  benchmark::DoNotOptimize(sink);
}
BENCHMARK(BM_TruthStep)->Unit(benchmark::kMicrosecond);

// Drone-drone distance for one pair and one step.
void BM_SynchronousDistance(benchmark::State& state) {
  int step = 0;
  double sink = 0;
  for (auto _ : state) {
    const double t = 0.01 * step;
    sink += synchronous_distance(path_point(t, 0), path_point(t + 0.01, 0), path_point(t, 2), path_point(t + 0.01, 2));
    if (++step > 2400) step = 0;
  }
  benchmark::DoNotOptimize(sink);
}
BENCHMARK(BM_SynchronousDistance);

// Building one E3 world (jitter + forest rejection sampling).
void BM_BuildWorldE3(benchmark::State& state) {
  const Scenario s = e3();
  std::uint64_t seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(build_world(s, seed++));
}
BENCHMARK(BM_BuildWorldE3)->Unit(benchmark::kMicrosecond);

// The simulator's own share of one 4-drone E3 trial at 1.5 m/s (27 s
// simulated): every drone's camera at 15 Hz into its own map, the truth check
// of every 0.01 s step and every drone pair's distance. Planning excluded.
// Real time / this = the speed-up before planning.
void BM_E3TrialSensingAndTruth(benchmark::State& state) {
  const Scenario s = e3();
  const World w = build_world(s, 1);
  const TruthChecker truth(w, s.swarm.body_radius);
  map::VoxelGridConfig gc;
  gc.bounds = w.bounds();
  gc.resolution = 0.1;
  gc.inflation = 0.3;
  const DepthCameraConfig cc = DepthCameraConfig::from(s.sensor, gc.resolution);
  const double lanes[4] = {-3, -1, 1, 3};
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<map::VoxelGrid> maps(4, map::VoxelGrid(gc));
    std::vector<DepthCamera> cams(4, DepthCamera(cc));
    state.ResumeTiming();
    double yaw[4] = {0, 0, 0, 0};
    double sink = 0;
    const int steps = 2700;  // 27 s at dt = 0.01
    for (int k = 0; k < steps; ++k) {
      const double t = 0.01 * k;
      Vec3 a[4], b[4];
      for (int i = 0; i < 4; ++i) {
        a[i] = path_point(t, lanes[i]);
        b[i] = path_point(t + 0.01, lanes[i]);
        sink += truth.check_segment(a[i], b[i]).min_clearance;
      }
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) sink += synchronous_distance(a[i], b[i], a[j], b[j]);
      if (k % 7 == 0)  // 15 Hz (every 6.67 steps; 7 is the nearest)
        for (int i = 0; i < 4; ++i) {
          yaw[i] = camera_yaw((b[i] - a[i]) / 0.01, yaw[i]);
          cams[i].sense(w, a[i], yaw[i], maps[i]);
        }
    }
    benchmark::DoNotOptimize(sink);
  }
  state.counters["realtime_factor"] =
      benchmark::Counter(27.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_E3TrialSensingAndTruth)->Unit(benchmark::kMillisecond)->Iterations(3);

// Where a whole trial's time goes, by phase (Simulation::phase_times, CPU
// of the stepping thread, one thread): trial 0 of a scenario file of
// scenarios/ at its own settings. Counters: simulated seconds, real-time
// factor (simulated / CPU), and each phase's share of the CPU in percent.
// One trial per run; the planner's 2 ms CPU budget makes trials differ from
// run to run, so repeat (--benchmark_repetitions) and read the spread.
//   bench_sim --benchmark_filter=TrialPhases --benchmark_repetitions=3
void BM_TrialPhases(benchmark::State& state, const char* file) {
  const Scenario s = load_scenario(std::string(VCORE_SOURCE_DIR) + "/scenarios/" + file);
  PhaseTimes sum;
  double simulated = 0.0;
  SimulationOptions so;
  so.profile_phases = true;
  for (auto _ : state) {
    Simulation sim(s, 0, so);
    while (sim.step()) {
    }
    simulated += sim.time();
    const PhaseTimes& p = sim.phase_times();
    sum.record += p.record;
    sum.sense += p.sense;
    sum.communicate += p.communicate;
    sum.plan += p.plan;
    sum.apply += p.apply;
    sum.move += p.move;
    sum.check += p.check;
  }
  const double total = sum.total();
  state.counters["sim_s"] = simulated / state.iterations();
  state.counters["rt_factor"] = simulated / (1e-3 * total);
  state.counters["plan_pct"] = 100.0 * sum.plan / total;
  state.counters["sense_pct"] = 100.0 * sum.sense / total;
  state.counters["check_pct"] = 100.0 * sum.check / total;
  state.counters["bus_pct"] = 100.0 * (sum.communicate + sum.apply) / total;
  state.counters["other_pct"] = 100.0 * (sum.record + sum.move) / total;
}
BENCHMARK_CAPTURE(BM_TrialPhases, e3_forest, "e3-forest.yaml")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_TrialPhases, scale_16, "scale-16.yaml")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_TrialPhases, scale_64, "scale-64.yaml")->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
