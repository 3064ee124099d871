// Example 04: the integrator's own map. The planner only queries
// vcore::map::OccupancyMap; this one is analytic: a terrain height field
// (two hills) plus round pillars, with no voxels at all. A lone drone flies
// 24 m at 1.2 m over it: over the hills' flanks, around the pillars.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "vcore/agent/agent.hpp"
#include "vcore/map/occupancy_map.hpp"

using namespace vcore;

class TerrainMap final : public map::OccupancyMap {
 public:
  /// Ground height h(x, y) [m]: two Gaussian hills.
  static double ground(double x, double y) {
    return 1.0 * std::exp(-((x - 8) * (x - 8) + (y - 0.5) * (y - 0.5)) / 4.0) +
           0.7 * std::exp(-((x - 16) * (x - 16) + (y + 1) * (y + 1)) / 3.0);
  }
  /// Occupied without inflation: under the ground or inside a pillar.
  static bool solid(const Vec3& p) {
    if (p.z() <= ground(p.x(), p.y())) return true;
    for (const Vec2& c : {Vec2(12, 0.3), Vec2(19, -0.4)})
      if ((p.head<2>() - c).norm() <= 0.35) return true;
    return false;
  }

  map::CellState raw_state(const Vec3& p) const override {
    if (!contains(p)) return map::CellState::kUnknown;
    return solid(p) ? map::CellState::kOccupied : map::CellState::kFree;
  }
  /// Inflated: occupied when a solid point lies within inflation() (checked
  /// on the centre and 14 points of a sphere of that radius).
  map::CellState state(const Vec3& p) const override {
    if (!contains(p)) return map::CellState::kUnknown;
    if (solid(p)) return map::CellState::kOccupied;
    const double r = inflation();
    for (int k = 0; k < 14; ++k) {
      Vec3 d = k < 6 ? Vec3::Unit(k / 2) * (k % 2 ? -1.0 : 1.0)
                     : Vec3(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1).normalized();
      if (solid(p + r * d)) return map::CellState::kOccupied;
    }
    return map::CellState::kFree;
  }
  double resolution() const override { return 0.1; }
  Box3 bounds() const override { return Box3(Vec3(-2, -6, 0), Vec3(28, 6, 3)); }
  double inflation() const override { return 0.3; }
  /// March in steps of half a cell; the first non-free point stops the ray.
  map::RayHit raycast(const Vec3& from, const Vec3& to, bool unknown_is_free) const override {
    map::RayHit hit;
    const double len = (to - from).norm();
    const double step = 0.5 * resolution();
    for (double s = 0.0; s <= len; s += step) {
      const Vec3 p = from + (len > 0 ? s / len : 0.0) * (to - from);
      const map::CellState c = state(p);
      if (c == map::CellState::kOccupied || (c == map::CellState::kUnknown && !unknown_is_free)) {
        hit.hit = true;
        hit.state = c;
        hit.point = p;
        hit.distance = s;
        return hit;
      }
    }
    hit.point = to;
    hit.distance = len;
    return hit;
  }
};

int main() {
  TerrainMap terrain;
  agent::AgentConfig cfg;
  cfg.mode = agent::FormationMode::kNone;  // one drone, no formation
  cfg.starts = {Vec3(0, 0, 1.2)};
  cfg.goals = {Vec3(24, 0, 1.2)};
  cfg.max_speed = 1.5;
  agent::Agent drone(cfg, 0, terrain);  // the agent keeps a reference: terrain outlives it

  State s;
  s.position = cfg.starts[0];
  std::optional<spline::UniformBSpline> traj;
  double t = 0.0, clearance = 1e9, top = 0.0;
  const double dt = 0.01;
  for (; t < 60.0 && !drone.arrived(); t += dt) {
    drone.on_odometry(s, t);
    agent::StepResult r = drone.step(t);
    if (r.trajectory) traj = std::move(r.trajectory);
    if (!traj) continue;
    const double te = std::min(t + dt, traj->end_time());
    s = State{traj->position(te), te < traj->end_time() ? traj->velocity(te) : Vec3::Zero(), Vec3::Zero()};
    clearance = std::min(clearance, s.position.z() - TerrainMap::ground(s.position.x(), s.position.y()));
    top = std::max(top, s.position.z());
    if (TerrainMap::solid(s.position)) {
      std::printf("hit the terrain at t = %.2f s, p = (%.2f, %.2f, %.2f)\n", t, s.position.x(), s.position.y(),
                  s.position.z());
      return 1;
    }
  }
  std::printf("terrain: at goal %s after %.1f s; lowest height above ground %.2f m, highest z %.2f m, %llu replans\n",
              drone.arrived() ? "yes" : "no", t, clearance, top,
              static_cast<unsigned long long>(drone.stats().replans));
  return drone.arrived() && clearance > 0.2 ? 0 : 1;
}
