// Example 08: software in the loop with vcore::sim::Simulation. A scenario
// (here a string; usually vcore::sim::load_scenario("my.yaml")) becomes one
// trial that the integrator steps: between two steps every drone's state,
// agent and own map can be read (or logged, or compared with a real
// drone's), and finish() hands over the record that vcore-sim's metrics
// and results.json are made of.
#include <cstdio>

#include "vcore/sim/metrics.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/simulation.hpp"

int main() {
  using namespace vcore;
  // Four drones 14 m past two trunks, depth cameras into their own maps.
  const sim::Scenario sc = sim::parse_scenario(R"(name: sil-example
seed: 5
time_limit: 40
world:
  bounds: {min: [-3, -8, 0], max: [20, 8, 3]}
  obstacles:
    - {type: cylinder, center: [5, -1.5], radius: 0.4, height: 3}
    - {type: cylinder, center: [8, 1.5], radius: 0.4, height: 3}
swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [14, 0, 0]
  max_speed: 1.5
)",
                                               "sil-example.yaml");
  sim::Simulation s(sc, /*trial=*/0);
  // One step is sc.sim.dt (10 ms) of shared time: record, faults, arrival,
  // sense, communicate, plan, move, check (vcore/sim/simulation.hpp).
  while (s.step()) {
    if (static_cast<long>(s.time() * 100 + 0.5) % 200 == 0) {  // every 2 s
      std::printf("t = %4.1f s:", s.time());
      for (int i = 0; i < s.size(); ++i) {
        const State& st = s.state(i);
        std::printf("  drone %d at x %5.2f (%.2f m/s, %lld cells seen occupied)", i, st.position.x(),
                    st.velocity.norm(), static_cast<long long>(s.map(i).count(map::CellState::kOccupied)));
      }
      std::printf("\n");
    }
  }
  const sim::TrialMetrics m = sim::compute_metrics(s.finish());
  std::printf("%s after %.1f s: traj len %.2f m, e_dev %.2f m, %d failed replans\n",
              m.success ? "home" : "failed", m.traj_time, m.traj_length, m.e_dev, m.failed_replans);
  return m.success ? 0 : 1;
}
