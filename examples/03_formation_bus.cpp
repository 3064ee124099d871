// Example 03: a 4-drone formation around the virtual core, each drone its
// own vcore::agent::Agent, every message through the simulator's in-process
// bus (vcore::sim::Bus: latency, loss). This is the loop an integrator
// writes; here the "flight controller" flies each trajectory exactly.
#include <cstdio>
#include <optional>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/bus.hpp"

int main() {
  using namespace vcore;
  const int n = 4;
  // A square of four drones flies 14 m in +x past two trunks.
  const Vec3List starts = {Vec3(0, -1.5, 1), Vec3(0, 1.5, 1), Vec3(-2, -1.5, 1), Vec3(-2, 1.5, 1)};
  Vec3List goals;
  for (const Vec3& s : starts) goals.push_back(s + Vec3(14, 0, 0));

  // Every drone gets its own map; here all know the same two trunks.
  map::VoxelGridConfig gc;
  gc.bounds = Box3(Vec3(-4, -6, 0), Vec3(16, 6, 3));
  gc.resolution = 0.1;
  gc.inflation = 0.3;  // body radius 0.2 m + 0.1 m
  std::vector<std::unique_ptr<map::VoxelGrid>> maps;
  for (int i = 0; i < n; ++i) {
    maps.push_back(std::make_unique<map::VoxelGrid>(gc));
    maps.back()->fill(map::CellState::kFree);
    for (const Vec2& c : {Vec2(5, 0.4), Vec2(8, -2.2)})
      for (double x = -0.4; x <= 0.4; x += 0.05)
        for (double y = -0.4; y <= 0.4; y += 0.05)
          if (x * x + y * y <= 0.16)
            for (double z = 0.05; z < 3; z += 0.1) maps.back()->set_occupied(Vec3(c.x() + x, c.y() + y, z));
  }

  // The formation is the drones' start positions (eq. 1-2): every agent
  // gets all starts and goals; defaults are the paper's parameters.
  agent::AgentConfig cfg;
  cfg.mode = agent::FormationMode::kVirtualCore;
  cfg.num_drones = n;
  cfg.starts = starts;
  cfg.goals = goals;
  cfg.max_speed = 1.5;
  cfg.core.speed = 1.0;
  std::vector<agent::Agent> agents;
  for (int i = 0; i < n; ++i) agents.emplace_back(cfg, i, *maps[i]);

  sim::BusConfig bc;
  bc.latency_s = 0.02;  // 20 ms one way
  bc.drop_rate = 0.05;  // 5 % of messages lost per receiver
  sim::Bus bus(n, bc);

  std::vector<State> state(n);
  std::vector<std::optional<spline::UniformBSpline>> traj(n);
  for (int i = 0; i < n; ++i) state[i].position = starts[i];
  std::vector<comm::Message> inbox;
  const double dt = 0.01;
  double t = 0.0, worst_gap = 1e9;
  bool all_home = false;
  for (; t < 40.0 && !all_home; t += dt) {
    bus.set_time(t);
    for (int i = 0; i < n; ++i) bus.set_position(i, state[i].position);
    for (int i = 0; i < n; ++i) {
      inbox.clear();
      bus.endpoint(i).receive(inbox);                              // what the radio delivered
      for (const auto& m : inbox) agents[i].on_message(m, t);
      agents[i].on_odometry(state[i], t);                           // the state estimate
      agent::StepResult r = agents[i].step(t);                      // plans when due
      if (r.trajectory) traj[i] = std::move(r.trajectory);          // new B-spline to fly
      for (const auto& m : r.outbox) bus.endpoint(i).publish(m);   // trajectories, core, search
    }
    all_home = true;
    for (int i = 0; i < n; ++i) {
      if (traj[i]) {
        const double te = std::min(t + dt, traj[i]->end_time());
        state[i] = State{traj[i]->position(te), te < traj[i]->end_time() ? traj[i]->velocity(te) : Vec3::Zero(),
                         Vec3::Zero()};
      }
      if (maps[i]->raw_state(state[i].position) == map::CellState::kOccupied) {
        std::printf("drone %d hit a trunk at t = %.2f s\n", i, t);
        return 1;
      }
      all_home = all_home && agents[i].arrived();
      for (int j = 0; j < i; ++j) worst_gap = std::min(worst_gap, (state[i].position - state[j].position).norm());
    }
  }
  std::printf("formation: %d drones home: %s after %.1f s; closest pair %.2f m; bus: %llu sent, %llu dropped\n", n,
              all_home ? "yes" : "no", t, worst_gap, static_cast<unsigned long long>(bus.sent()),
              static_cast<unsigned long long>(bus.dropped()));
  for (int i = 0; i < n; ++i)
    std::printf("  drone %d: %llu replans, core version %u\n", i,
                static_cast<unsigned long long>(agents[i].stats().replans), agents[i].core_version());
  return all_home && worst_gap > 0.4 ? 0 : 1;  // two bodies of 0.2 m must never touch
}
