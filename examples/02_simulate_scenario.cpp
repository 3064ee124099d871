// Example 02: run one trial of a scenario file with the simulator library
// and print its metrics (what `vcore-sim run` does for many trials).
#include <cstdio>

#include "vcore/sim/runner.hpp"
#include "vcore/sim/scenario.hpp"

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : VCORE_SOURCE_DIR "/scenarios/e2-cylinder.yaml";
  vcore::sim::Scenario sc = vcore::sim::load_scenario(path);
  const vcore::sim::TrialMetrics m = vcore::sim::compute_metrics(vcore::sim::run_trial(sc, 0));
  std::printf("%s / %s: %s, traj length %.2f m, e_dev %.2f m, traj time %.2f s, %zu replans\n",
              sc.name.c_str(), sc.method.c_str(), m.success ? "success" : vcore::sim::to_string(m.failure),
              m.traj_length, m.e_dev, m.traj_time, m.replan_ms.size());
  return m.success ? 0 : 1;
}
