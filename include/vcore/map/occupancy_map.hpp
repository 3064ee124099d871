#pragma once
/// @file occupancy_map.hpp
/// The occupancy query interface (paper section III-A: grids are free,
/// occupied or unknown). Integrators implement it over their own map; vcore
/// ships a dense voxel grid (vcore/map/voxel_grid.hpp) and an OctoMap adapter
/// (target vcore::octomap, vcore/map/octomap_map.hpp).
///
/// Queries report the *inflated* map: a point is occupied when an occupied
/// cell lies within the map's inflation radius, so planners can treat the
/// drone as a point.
#include <iosfwd>

#include "vcore/core/types.hpp"

namespace vcore::map {

enum class CellState : unsigned char { kFree = 0, kOccupied = 1, kUnknown = 2 };
const char* to_string(CellState s) noexcept;
std::ostream& operator<<(std::ostream& os, CellState s);

/// Result of a ray cast from `from` towards `to`.
struct RayHit {
  bool hit = false;          ///< a non-free cell was met before `to`
  CellState state = CellState::kFree;  ///< state of the first non-free cell met
  Vec3 point = Vec3::Zero(); ///< centre of that cell (or `to` when !hit)
  double distance = 0.0;     ///< from `from` to `point` [m]
};

class OccupancyMap {
 public:
  virtual ~OccupancyMap() = default;

  /// State of the cell holding p (inflated). Outside bounds(): kUnknown.
  virtual CellState state(const Vec3& p) const = 0;
  /// State of the cell holding p without inflation (raw sensor evidence).
  virtual CellState raw_state(const Vec3& p) const = 0;
  /// Cell edge length [m].
  virtual double resolution() const = 0;
  /// Axis-aligned volume the map covers [m].
  virtual Box3 bounds() const = 0;
  /// Walk the cells from `from` to `to`; stop at the first cell that is not
  /// free (inflated). When `unknown_is_free`, only occupied cells stop it.
  virtual RayHit raycast(const Vec3& from, const Vec3& to, bool unknown_is_free = false) const = 0;
  /// Inflation radius applied by state() [m].
  virtual double inflation() const = 0;

  bool is_occupied(const Vec3& p) const { return state(p) == CellState::kOccupied; }
  bool is_free(const Vec3& p) const { return state(p) == CellState::kFree; }
  bool is_unknown(const Vec3& p) const { return state(p) == CellState::kUnknown; }
  bool contains(const Vec3& p) const { return bounds().contains(p); }
};

}  // namespace vcore::map
