// Replan time of a vcore drone in E3 (docs/performance.md): the agents of whole
// simulated E3 trials (4 drones, 1.5 m/s, partially known maps, reciprocal
// and core terms) are timed per replan; median, p99 and worst go out as
// counters. One benchmark iteration = one trial (seed = 1 + iteration).
#include <benchmark/benchmark.h>

#include <algorithm>

#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"

namespace {

void BM_VcoreReplanInE3(benchmark::State& state) {
  vcore::sim::Scenario sc = vcore::sim::load_scenario(VCORE_SOURCE_DIR "/scenarios/e3-forest.yaml");
  sc.method = state.range(0) == 0 ? "vcore" : "ego_swarm";
  std::vector<double> ms;
  int trial = 0;
  for (auto _ : state) {
    const vcore::sim::TrialRecord rec = vcore::sim::run_trial(sc, trial++);
    ms.insert(ms.end(), rec.replan_ms.begin(), rec.replan_ms.end());
  }
  std::sort(ms.begin(), ms.end());
  auto q = [&](double f) { return ms.empty() ? 0.0 : ms[std::min(ms.size() - 1, static_cast<std::size_t>(f * ms.size()))]; };
  state.counters["replans"] = static_cast<double>(ms.size());
  state.counters["replan_median_ms"] = q(0.5);
  state.counters["replan_p99_ms"] = q(0.99);
  state.counters["replan_max_ms"] = ms.empty() ? 0.0 : ms.back();
  state.SetLabel(sc.method);
}
BENCHMARK(BM_VcoreReplanInE3)->Arg(0)->Arg(1)->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
