#pragma once
/// @file world.hpp
/// The true world of a trial: exact shapes (vertical cylinders, yawed boxes)
/// inside axis-aligned bounds, built per trial from a WorldSpec and the
/// trial's seed. Only the simulator (sensing, truth, plots) reads it; no
/// planner ever does.
#include <cstdint>
#include <limits>
#include <vector>

#include "vcore/core/types.hpp"
#include "vcore/sim/world_spec.hpp"

namespace vcore::sim {

struct Scenario;  // vcore/sim/scenario.hpp

/// A vertical solid cylinder standing on z = 0 up to z = height.
struct Cylinder {
  Vec2 center = Vec2::Zero();  ///< axis position (x, y) [m]
  double radius = 0.5;         ///< [m], > 0
  double height = 3.0;         ///< [m], > 0
};

/// A solid box: centroid, edge lengths along its own axes, yaw about +z.
struct Box {
  Vec3 center = Vec3::Zero();  ///< [m]
  Vec3 size = Vec3::Ones();    ///< full edge lengths [m], > 0
  double yaw = 0.0;            ///< rotation about +z [rad]
};

/// Ray-shape intersection: distance along a unit direction to the first
/// surface point, or +infinity when the ray misses. A ray starting inside
/// the solid returns 0.
double ray_cast(const Cylinder& c, const Vec3& origin, const Vec3& unit_dir);
double ray_cast(const Box& b, const Vec3& origin, const Vec3& unit_dir);
/// Signed distance from p to the surface (negative inside) [m].
double signed_distance(const Cylinder& c, const Vec3& p);
double signed_distance(const Box& b, const Vec3& p);
/// Axis-aligned bounding box of the solid.
Box3 aabb(const Cylinder& c);
Box3 aabb(const Box& b);

/// What one generator of the WorldSpec produced.
struct GeneratorReport {
  int requested = 0;  ///< `count` in the file
  int placed = 0;     ///< trunks placed (< requested when rejection sampling gave up)
  int attempts = 0;   ///< candidate draws used
};

/// The shapes of one trial (value type; cheap to copy for a few hundred shapes).
class World {
 public:
  World() = default;
  explicit World(const Box3& bounds) : bounds_(bounds) {}

  void add(const Cylinder& c) { cylinders_.push_back(c); }
  void add(const Box& b) { boxes_.push_back(b); }

  const Box3& bounds() const noexcept { return bounds_; }
  const std::vector<Cylinder>& cylinders() const noexcept { return cylinders_; }
  const std::vector<Box>& boxes() const noexcept { return boxes_; }
  const std::vector<GeneratorReport>& generator_reports() const noexcept { return reports_; }
  std::vector<GeneratorReport>& generator_reports() noexcept { return reports_; }

  /// Distance along `unit_dir` from `origin` to the first obstacle surface,
  /// or +infinity when no obstacle is hit within `max_range` [m]. Exact and
  /// analytic (cylinder side and caps; box by slabs in the box frame). The
  /// bounds (floor, ceiling) are not obstacles.
  double ray_cast(const Vec3& origin, const Vec3& unit_dir,
                  double max_range = std::numeric_limits<double>::infinity()) const;
  /// Signed distance to the nearest obstacle surface (negative inside one);
  /// +infinity in an empty world [m].
  double distance(const Vec3& p) const;
  /// p lies inside (or on) some obstacle.
  bool inside(const Vec3& p) const { return distance(p) <= 0.0; }
  /// p lies inside the bounds (closed box).
  bool in_bounds(const Vec3& p) const { return bounds_.contains(p); }

 private:
  Box3 bounds_ = Box3(Vec3::Zero(), Vec3::Zero());
  std::vector<Cylinder> cylinders_;
  std::vector<Box> boxes_;
  std::vector<GeneratorReport> reports_;
};

/// Build the world of one trial.
///
/// Random draws, all from one std::mt19937_64 seeded with `trial_seed`, each
/// uniform value u = (engine() >> 11) * 2^-53 in [0, 1) (portable, unlike
/// std::uniform_real_distribution), in this order:
///  1. for each `obstacles` entry in file order, for each centre component
///     (x, y, z) whose jitter is > 0: one draw, offset = (2u - 1) * jitter;
///  2. for each forest generator in file order, until `count` trunks are
///     placed or 200 * count + 1000 candidates were drawn: x, y, radius (three
///     draws per candidate). A candidate is rejected when its surface is nearer
///     than `min_gap` to an earlier trunk or fixed cylinder (horizontal), or
///     nearer than `keep_clear` to any of `clear_points` (horizontal).
/// Generators that give up report placed < requested in
/// World::generator_reports(); it is not an error.
World build_world(const WorldSpec& spec, std::uint64_t trial_seed, const Vec3List& clear_points);
/// Same, keeping the generators clear of every start and goal of the swarm
/// (include vcore/sim/scenario.hpp to call it).
World build_world(const Scenario& scenario, std::uint64_t trial_seed);

}  // namespace vcore::sim
