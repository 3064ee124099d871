#pragma once
/// @file world_spec.hpp
/// The `world` section of a scenario file (docs/scenarios.md) as value
/// types: the bounds, fixed obstacles and random forest generators. Read by
/// the scenario loader (vcore/sim/scenario.hpp), turned into the shapes of
/// one trial by build_world (vcore/sim/world.hpp); neither of those headers
/// includes the other.
#include <vector>

#include "vcore/core/types.hpp"

namespace vcore::sim {

/// One fixed obstacle of `world.obstacles`.
struct ObstacleSpec {
  enum class Type { kCylinder, kBox };
  Type type = Type::kCylinder;
  /// Cylinder: `center: [x, y]` (z = 0 is its base, z is stored as 0).
  /// Box: `center: [x, y, z]`, its centroid. [m]
  Vec3 center = Vec3::Zero();
  double radius = 0.0;  ///< cylinder radius [m], > 0 (cylinder only, required)
  double height = 3.0;  ///< cylinder height from z = 0 [m], > 0 (cylinder only)
  Vec3 size = Vec3::Zero();  ///< box edge lengths along its own x, y, z [m], > 0 (box only, required)
  double yaw_deg = 0.0;      ///< box rotation about +z [deg] (box only)
  /// Per-trial jitter: the centre moves by a uniform draw in [-jitter, +jitter]
  /// per component (box: [3]; cylinder (extension): [2], z stored 0). [m], >= 0
  Vec3 jitter = Vec3::Zero();
  int line = 0;  ///< line of this obstacle in the file
};

/// `world.generators[i]` with `type: forest`: random vertical trunks.
struct ForestSpec {
  Vec2 region_min = Vec2::Zero();  ///< region.min [m] (required)
  Vec2 region_max = Vec2::Zero();  ///< region.max [m] (required)
  int count = 0;                   ///< number of trunks (required), >= 0
  double radius_min = 0.2;         ///< radius: [lo, hi], uniform [m]
  double radius_max = 0.5;
  double height = 3.0;             ///< trunk height from z = 0 [m]
  double min_gap = 0.8;            ///< min free space between trunk surfaces [m]
  double keep_clear = 1.5;         ///< no trunk surface within this of a start or goal [m]
  int line = 0;
};

/// `world`.
struct WorldSpec {
  Box3 bounds;  ///< flight volume; leaving it is a failure [m] (required)
  std::vector<ObstacleSpec> obstacles;  ///< default none
  std::vector<ForestSpec> generators;   ///< default none (only `forest` exists)
};

}  // namespace vcore::sim
