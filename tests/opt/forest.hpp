#pragma once
// Test-only helpers of module opt: an analytic OccupancyMap over vertical
// cylinders (for unit tests without a grid) and the seeded E3 forest
// generator (E3 in docs/scenarios.md), plus filling a VoxelGrid.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "vcore/map/occupancy_map.hpp"
#include "vcore/map/voxel_grid.hpp"

namespace vcore::opt::test {

struct Cylinder {
  double x, y, radius;  ///< axis at (x, y), full height of the map [m]
};

/// Analytic map: occupied when within radius + inflation of an axis
/// (z in bounds); raycast marches at resolution/2.
class CylinderMap final : public map::OccupancyMap {
 public:
  CylinderMap(std::vector<Cylinder> c, Box3 bounds, double inflation, double resolution = 0.1)
      : cyl_(std::move(c)), bounds_(bounds), inflation_(inflation), res_(resolution) {}
  map::CellState state(const Vec3& p) const override { return eval(p, inflation_); }
  map::CellState raw_state(const Vec3& p) const override { return eval(p, 0.0); }
  double resolution() const override { return res_; }
  Box3 bounds() const override { return bounds_; }
  double inflation() const override { return inflation_; }
  map::RayHit raycast(const Vec3& from, const Vec3& to, bool unknown_is_free) const override {
    map::RayHit r;
    r.point = to;
    const double len = (to - from).norm();
    for (double s = 0; s <= len; s += 0.5 * res_) {
      const Vec3 x = from + (len > 0 ? s / len : 0.0) * (to - from);
      const map::CellState st = state(x);
      if (st == map::CellState::kOccupied || (st == map::CellState::kUnknown && !unknown_is_free)) {
        r.hit = true;
        r.state = st;
        r.point = x;
        r.distance = s;
        return r;
      }
    }
    r.distance = len;
    return r;
  }
  const std::vector<Cylinder>& cylinders() const { return cyl_; }
  /// Cells with x beyond this are unknown (not seen; +inf: every cell known).
  double unknown_beyond_x = std::numeric_limits<double>::infinity();

 private:
  map::CellState eval(const Vec3& p, double infl) const {
    if (!bounds_.contains(p) || p.x() > unknown_beyond_x) return map::CellState::kUnknown;
    for (const Cylinder& c : cyl_) {
      const double dx = p.x() - c.x, dy = p.y() - c.y, r = c.radius + infl;
      if (dx * dx + dy * dy <= r * r) return map::CellState::kOccupied;
    }
    return map::CellState::kFree;
  }
  std::vector<Cylinder> cyl_;
  Box3 bounds_;
  double inflation_, res_;
};

/// E3 forest: x in [4, 32], y in [-12, 12], `count` trunks of radius
/// 0.25..0.45, min gap 0.8 m between trunk surfaces, 1.5 m clear around
/// the given keep-clear points (start, goal). Deterministic in `seed`.
inline std::vector<Cylinder> make_forest(unsigned seed, const std::vector<Vec3>& keep_clear, int count = 70) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(4.0, 32.0), uy(-12.0, 12.0), ur(0.25, 0.45);
  std::vector<Cylinder> out;
  for (int tries = 0; tries < 100000 && static_cast<int>(out.size()) < count; ++tries) {
    const Cylinder c{ux(rng), uy(rng), ur(rng)};
    bool ok = true;
    for (const Vec3& k : keep_clear)
      if (std::hypot(c.x - k.x(), c.y - k.y()) < c.radius + 1.5) ok = false;
    for (const Cylinder& o : out)
      if (std::hypot(c.x - o.x, c.y - o.y) < c.radius + o.radius + 0.8) ok = false;
    if (ok) out.push_back(c);
  }
  return out;
}

/// Fully known VoxelGrid: every cell free, then each cell whose centre lies
/// within a trunk (or whose cell square touches it) occupied.
inline void fill_grid(map::VoxelGrid& g, const std::vector<Cylinder>& trunks) {
  g.fill(map::CellState::kFree);
  const double res = g.resolution();
  const Box3 b = g.bounds();
  for (const Cylinder& c : trunks) {
    // Mark cells intersecting the disc (conservative: centre within r + half diagonal).
    const double r = c.radius + 0.5 * res * std::sqrt(2.0);
    for (double x = c.x - r; x <= c.x + r + 1e-9; x += res * 0.5)
      for (double y = c.y - r; y <= c.y + r + 1e-9; y += res * 0.5) {
        const std::int64_t idx = g.index_of(Vec3(x, y, b.min().z() + 0.5 * res));
        if (idx < 0) continue;
        const Vec3 cc = g.center_of(idx);
        // Closest point of the cell square to the axis.
        const double qx = std::clamp(c.x, cc.x() - 0.5 * res, cc.x() + 0.5 * res);
        const double qy = std::clamp(c.y, cc.y() - 0.5 * res, cc.y() + 0.5 * res);
        if (std::hypot(qx - c.x, qy - c.y) > c.radius) continue;
        for (double z = b.min().z() + 0.5 * res; z < b.max().z(); z += res) g.set_occupied(Vec3(cc.x(), cc.y(), z));
      }
  }
}

}  // namespace vcore::opt::test

#include <functional>
#include <optional>
#include <sstream>
#include <string>

#include "vcore/opt/local_planner.hpp"

namespace vcore::opt::test {

struct FlightConfig {
  Vec3 start = Vec3(0, 0, 1);
  Vec3 goal = Vec3(36, 0, 1);
  double replan_period = 1.0;   ///< s
  double step = 0.1;            ///< s, loop step (collision look-ahead checks)
  double time_limit = 60.0;     ///< s
  double goal_tolerance = 0.3;  ///< m
  double body_radius = 0.2;     ///< m
  /// Optional ground truth map (inflated by the body radius): every flown
  /// sample must be non-occupied on it (used for real maps without trunks).
  const map::OccupancyMap* truth = nullptr;
};

struct FlightOutcome {
  bool reached = false;
  bool collided = false;
  bool ran_off = false;         ///< reached the end of a trajectory while still moving
  double time = 0.0;            ///< s
  double min_clearance = 1e9;   ///< m, trunk surface to drone centre, minus nothing
  double max_vel = 0.0;         ///< max per-axis |v| flown [m/s]
  double max_acc = 0.0;         ///< max per-axis |a| flown [m/s^2]
  int plans = 0, failed_plans = 0, approximate_plans = 0;
  std::vector<double> plan_ms;
  std::string problem;          ///< first problem seen
};

/// Flies one drone through `trunks` on `map` with receding-horizon replans,
/// executing each trajectory perfectly; checks the flown path densely
/// against the true cylinders. `on_request` sees every request (for benchmarks).
inline FlightOutcome fly(const std::vector<Cylinder>& trunks, const map::OccupancyMap& map, LocalPlanner& planner,
                         const FlightConfig& fc = {},
                         const std::function<void(const PlanRequest&)>& on_request = {}) {
  FlightOutcome out;
  std::optional<spline::UniformBSpline> traj;
  State hover;
  hover.position = fc.start;
  double last_plan = -1e9;
  bool need = true;
  const double vmax = planner.config().max_vel;
  auto state_at = [&](double t) {
    if (!traj) return hover;
    State s;
    s.position = traj->position(t);
    s.velocity = t <= traj->end_time() ? traj->velocity(t) : Vec3::Zero();
    s.acceleration = t <= traj->end_time() ? traj->acceleration(t) : Vec3::Zero();
    return s;
  };
  for (double t = 0.0; t <= fc.time_limit + 1e-9; t += fc.step) {
    const State now = state_at(t);
    if ((now.position - fc.goal).norm() < fc.goal_tolerance && now.velocity.norm() < 0.5) {
      out.reached = true;
      out.time = t;
      break;
    }
    if (traj && t > traj->end_time() && traj->velocity(traj->end_time()).norm() > 0.3 && !out.ran_off) {
      out.ran_off = true;
      if (out.problem.empty()) out.problem = "ran off the end of a trajectory at t=" + std::to_string(t);
    }
    // Replan when due, after a failure, or when the current trajectory
    // collides on the map soon.
    if (traj && !need) {
      if (first_collision(*traj, map, t, std::min(traj->end_time(), t + 1.5), 0.02)) need = true;
    }
    if (need || t - last_plan >= fc.replan_period - 1e-9) {
      PlanRequest rq;
      rq.start_time = t;
      rq.start = now;
      rq.local_goal = fc.goal;
      rq.map = &map;
      rq.previous = traj ? &*traj : nullptr;
      if (on_request) on_request(rq);
      const PlanResult r = planner.plan(rq);
      ++out.plans;
      out.plan_ms.push_back(r.compute_ms);
      if (r.status == PlanStatus::kFailed) {
        ++out.failed_plans;
        need = true;
      } else {
        if (r.status == PlanStatus::kApproximate) ++out.approximate_plans;
        traj = r.trajectory;
        last_plan = t;
        need = false;
      }
      if (!traj) {
        hover = now;
        continue;
      }
    }
    // Execute [t, t + step] and check it densely.
    if (traj) {
      for (double u = t; u < t + fc.step; u += 0.005) {
        const Vec3 x = traj->position(u);
        if (!map.bounds().contains(x) && !out.collided) {
          out.collided = true;
          std::ostringstream os;
          os << "left the map at t=" << u << " pos=" << x.transpose();
          if (out.problem.empty()) out.problem = os.str();
        }
        if (fc.truth && fc.truth->is_occupied(x) && !out.collided) {
          out.collided = true;
          std::ostringstream os;
          os << "occupied (truth map) at t=" << u << " pos=" << x.transpose();
          if (out.problem.empty()) out.problem = os.str();
        }
        for (const Cylinder& c : trunks) {
          const double d = std::hypot(x.x() - c.x, x.y() - c.y) - c.radius;
          out.min_clearance = std::min(out.min_clearance, d);
          if (d <= fc.body_radius && !out.collided) {
            out.collided = true;
            std::ostringstream os;
            os << "collision at t=" << u << " pos=" << x.transpose() << " trunk (" << c.x << ", " << c.y << ", r "
               << c.radius << ") clearance " << d;
            if (out.problem.empty()) out.problem = os.str();
          }
        }
        if (u <= traj->end_time()) {
          out.max_vel = std::max(out.max_vel, traj->velocity(u).cwiseAbs().maxCoeff());
          out.max_acc = std::max(out.max_acc, traj->acceleration(u).cwiseAbs().maxCoeff());
        }
      }
    }
    (void)vmax;
  }
  if (!out.reached && out.problem.empty()) {
    std::ostringstream os;
    os << "goal not reached in " << fc.time_limit << " s; at " << state_at(fc.time_limit).position.transpose()
       << ", plans " << out.plans << " failed " << out.failed_plans;
    out.problem = os.str();
  }
  return out;
}

/// opt::first_conflict by its definition: every neighbour at every sample
/// (the reference for the culled implementation's test and benchmark).
inline std::optional<Conflict> first_conflict_by_definition(const spline::UniformBSpline& tr,
                                                            const std::vector<Neighbour>& nbs, double t0, double t1,
                                                            double step, double min_distance,
                                                            ConflictRule rule = ConflictRule::kStrict) {
  t0 = std::max(t0, tr.start_time());
  t1 = std::min(t1, tr.end_time());
  if (t1 < t0) return std::nullopt;
  auto distance = [&](const Neighbour& nb, double t) {
    const double tn = std::clamp(t, nb.trajectory.start_time(), nb.trajectory.end_time());
    return (nb.trajectory.position(tn) - tr.position(t)).norm();
  };
  auto at = [&](double t) -> std::optional<Conflict> {
    for (const Neighbour& nb : nbs) {
      if (nb.trajectory.empty()) continue;
      double dmin = min_distance + nb.margin;
      if (rule == ConflictRule::kNoCloserThanAtStart) dmin = std::min(dmin, distance(nb, t0) - 1e-3);
      const double d = distance(nb, t);
      if (dmin > 0.0 && d < dmin) return Conflict{t, nb.id, d};
    }
    return std::nullopt;
  };
  for (double t = t0; t < t1; t += step)
    if (auto c = at(t)) return c;
  return at(t1);
}

inline map::VoxelGridConfig forest_grid_config(double inflation = 0.3) {
  map::VoxelGridConfig g;
  g.bounds = Box3(Vec3(-5, -15, 0), Vec3(45, 15, 3));
  g.resolution = 0.1;
  g.inflation = inflation;
  return g;
}

}  // namespace vcore::opt::test
