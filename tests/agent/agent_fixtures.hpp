#pragma once
// Shared fixtures of the agent tests: a line of drones flying 12 m along +x
// and a fully known free map around them.
#include "vcore/agent/agent.hpp"
#include "vcore/map/voxel_grid.hpp"

namespace vcore::test {

inline agent::AgentConfig line_config(int n, agent::FormationMode mode) {
  agent::AgentConfig c;
  c.mode = mode;
  c.num_drones = n;
  for (int i = 0; i < n; ++i) {
    c.starts.push_back(Vec3(0, 2.0 * i - (n - 1), 1));
    c.goals.push_back(c.starts.back() + Vec3(12, 0, 0));
  }
  c.max_speed = 1.5;
  c.core.speed = 1.0;
  // Budgets of work, not CPU time: every flight of the tests the same on
  // any machine and under any load (a loaded CI machine cut plans the
  // CPU clock let through).
  c.planner.budget_clock = opt::BudgetClock::kWork;
  return c;
}

/// A grid over `bounds` at the tests' 0.1 m cells and 0.3 m inflation,
/// every cell `fill`.
inline map::VoxelGrid test_grid(const Box3& bounds, map::CellState fill) {
  map::VoxelGridConfig g;
  g.bounds = bounds;
  g.resolution = 0.1;
  g.inflation = 0.3;
  map::VoxelGrid m(g);
  m.fill(fill);
  return m;
}

inline map::VoxelGrid free_map() { return test_grid(Box3(Vec3(-3, -6, 0), Vec3(16, 6, 3)), map::CellState::kFree); }

}  // namespace vcore::test
