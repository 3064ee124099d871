// Example 01: one drone plans through a forest on a receding horizon.
// The map is a VoxelGrid that knows the trunks; the agent plans every second
// (or when its trajectory would collide) and we fly its trajectories exactly.
#include <cstdio>
#include <random>

#include "vcore/agent/agent.hpp"
#include "vcore/map/voxel_grid.hpp"

int main() {
  using namespace vcore;
  // A 40 x 12 m forest of 40 trunks (seeded), fully known to the planner.
  map::VoxelGridConfig gc;
  gc.bounds = Box3(Vec3(-2, -6, 0), Vec3(40, 6, 3));
  gc.resolution = 0.1;
  gc.inflation = 0.3;  // body radius 0.2 m + one cell
  map::VoxelGrid map(gc);
  map.fill(map::CellState::kFree);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(4, 32), uy(-5, 5);
  int trunks = 0;
  while (trunks < 40) {
    const Vec2 c(ux(rng), uy(rng));
    if (std::abs(c.y()) < 0.6 && (c.x() < 6 || c.x() > 30)) continue;
    for (double x = -0.3; x <= 0.3; x += 0.05)
      for (double y = -0.3; y <= 0.3; y += 0.05)
        if (x * x + y * y <= 0.09)
          for (double z = 0.05; z < 3; z += 0.1) map.set_occupied(Vec3(c.x() + x, c.y() + y, z));
    ++trunks;
  }

  agent::AgentConfig cfg;
  cfg.mode = agent::FormationMode::kNone;  // a lone drone: no formation terms
  cfg.starts = {Vec3(0, 0, 1)};
  cfg.goals = {Vec3(36, 0, 1)};
  cfg.max_speed = 2.0;
  agent::Agent drone(cfg, 0, map);

  State s;
  s.position = cfg.starts[0];
  std::optional<spline::UniformBSpline> traj;
  double t = 0.0, length = 0.0;
  const double dt = 0.01;
  for (; t < 60.0 && !drone.arrived(); t += dt) {
    drone.on_odometry(s, t);
    agent::StepResult r = drone.step(t);
    if (r.trajectory) traj = std::move(r.trajectory);
    if (!traj) continue;
    const double te = std::min(t + dt, traj->end_time());
    const Vec3 p = traj->position(te);
    length += (p - s.position).norm();
    s = State{p, te < traj->end_time() ? traj->velocity(te) : Vec3::Zero(), Vec3::Zero()};
    if (map.raw_state(s.position) == map::CellState::kOccupied) {
      std::printf("collision at t = %.2f s\n", t);
      return 1;
    }
  }
  const auto& st = drone.stats();
  std::printf("forest: %d trunks; flew %.1f m in %.1f s, %llu replans (%llu failed), at goal: %s\n", trunks,
              length, t, static_cast<unsigned long long>(st.replans),
              static_cast<unsigned long long>(st.plan_failures), drone.arrived() ? "yes" : "no");
  return drone.arrived() ? 0 : 1;
}
