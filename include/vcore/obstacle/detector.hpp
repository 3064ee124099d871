#pragma once
/// @file detector.hpp
/// Large-obstacle detection along the virtual-core trajectory (paper
/// section III-A, Alg. 1, Fig. 4) on the drone's own map.
///
/// Walk: from `now` the core spline is sampled every `step` metres of arc
/// length (Delta s). At the first sample whose cell holds raw obstacle
/// evidence (OccupancyMap::raw_state == kOccupied; inflation is ignored: it
/// would merge nearby obstacles and widen every one by the inflation radius):
///  1. GetObstacleFrontiers: flood fill (26-connected) of the occupied cells
///     around the hit, bounded to a horizontal radius `region_radius`, a
///     height band |z - z_hit| <= band_half_height and `max_region_cells`
///     cells. The obstacle frontiers (OFs) are the region's cells with a
///     6-neighbour that is free or unknown.
///  2. PCA of the OFs' horizontal coordinates (Eigen SelfAdjointEigenSolver):
///     principal direction d (unit, horizontal, sign: x > 0, or y > 0 when
///     x == 0).
///  3. ExistFreeNeighbors: for each end of the OFs along d, the slab of cells
///     just beyond the end (depth free_neighbor_depth along +/-d, the OFs'
///     lateral extent at that end, the height band) is inspected; the end has
///     free neighbours when it holds at least min_free_neighbors free cells.
///     Free neighbours at either end: the obstacle is passable
///     (JumpObstacle: the walk skips the samples inside the region and goes
///     on). Otherwise GetEndPoints: p_e1 / p_e2 are the OFs' extremes along
///     +d / -d on the principal axis, at the height of the hit, and the
///     obstacle is large when |p_e1 - p_e2| > delta. A small obstacle
///     without free neighbours is skipped like a passable one.
///  Partial views: an end whose slab is mostly unknown is flagged
///  end_unknown; the endpoint is then the known extent of the obstacle (the
///  obstacle may go on), and `partial` is set. An end cut by the region
///  bounds is flagged `truncated`.
///
/// The detector keeps its work buffers (a dense window around the hit), so
/// repeated calls allocate nothing once warmed up. No throw after
/// construction; no clock but the measured compute time.
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "vcore/core/paper.hpp"
#include "vcore/core/types.hpp"
#include "vcore/core/zeroed_memory.hpp"
#include "vcore/map/occupancy_map.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::obstacle {

struct DetectorConfig {
  /// Delta s: arc-length step of the walk along the core [m], > 0.
  double step = 0.1;
  /// delta: an obstacle is large when |p_e1 - p_e2| > delta [m], > 0 (paper: 4 m).
  double large_threshold = paper::kLargeObstacleDelta;
  /// Arc length of the core checked from `now` [m]; <= 0: up to its end.
  double horizon = 0.0;
  /// Horizontal radius of the flood fill around the hit [m], > 0.
  double region_radius = 10.0;
  /// Half height of the band of cells the flood fill keeps [m], >= 0
  /// (keeps the floor and ceiling out of the region).
  double band_half_height = 0.3;
  /// Largest number of cells of one region, > 0.
  int max_region_cells = 200000;
  /// Depth of the slab beyond an end searched for free neighbours [m], > 0.
  double free_neighbor_depth = 0.5;
  /// Free cells a slab needs to count as free neighbours, >= 1.
  int min_free_neighbors = 3;
  /// ... and at least this fraction of the slab's cells free, in [0, 1]:
  /// a slab mostly unknown (a wall seen only in part, a few free cells
  /// from grazing rays) is no gap.
  double min_free_fraction = 0.0;
  /// OFs within this distance of an end (along d) give the slab's lateral extent [m], > 0.
  double end_slice = 0.3;
  /// find_boundary_point(): radius around the received endpoint searched
  /// for the obstacle in the own map [m], > 0.
  double boundary_search_radius = 1.5;
  /// Free neighbours make an obstacle passable (JumpObstacle) only at an
  /// end within this distance of the collision point along the principal
  /// direction [m]: "free neighbours around the collision point" (Fig. 4a).
  /// A wall whose ends are both farther away is judged by its extent even
  /// when the drone sees past its ends. <= 0 (default): large_threshold / 2.
  double free_neighbor_reach = 0.0;
  /// Throws ConfigError naming the field.
  void validate() const;
};

enum class DetectionStatus {
  kClear = 0,       ///< the checked core crosses no occupied cell
  kPassable,        ///< obstacles met, none large (each passable or small): see `obstacles_skipped`
  kLargeObstacle,   ///< a large obstacle: endpoints, direction, collision point set
  kInvalidInput,    ///< empty spline, non-finite `now`, or a zero-resolution map
};
const char* to_string(DetectionStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, DetectionStatus s);

/// Why an obstacle met on the core was judged the way it was.
enum class ObstacleVerdict {
  kNone = 0,
  kFreeNeighbors,  ///< free neighbours at an end: passable (JumpObstacle)
  kSmall,          ///< no free neighbours, |p_e1 - p_e2| <= delta: skipped
  kLarge,          ///< no free neighbours, |p_e1 - p_e2| > delta
};
const char* to_string(ObstacleVerdict v) noexcept;
std::ostream& operator<<(std::ostream& os, ObstacleVerdict v);

/// Analysis of one connected obstacle region (also the output of the
/// local step of the boundary search).
struct ObstacleAnalysis {
  ObstacleVerdict verdict = ObstacleVerdict::kNone;
  Vec3 seed = Vec3::Zero();              ///< occupied point the flood fill started from [m]
  Vec3 principal_direction = Vec3::UnitX();  ///< unit, horizontal
  Vec3 endpoint1 = Vec3::Zero();         ///< p_e1: extreme along +d [m]
  Vec3 endpoint2 = Vec3::Zero();         ///< p_e2: extreme along -d [m]
  double extent = 0.0;                   ///< |p_e1 - p_e2| [m]
  int region_cells = 0;
  int frontier_count = 0;                ///< number of OFs
  bool free_neighbors1 = false;          ///< free neighbours beyond p_e1
  bool free_neighbors2 = false;
  Vec3 free_center1 = Vec3::Zero();      ///< centre of the free neighbours beyond p_e1 (when any)
  Vec3 free_center2 = Vec3::Zero();
  bool end1_unknown = false;             ///< the slab beyond p_e1 is mostly unknown
  bool end2_unknown = false;
  bool truncated = false;                ///< the region hit the radius or cell bound
  /// An end is unknown: the endpoints are the known extent only.
  bool partial() const noexcept { return end1_unknown || end2_unknown; }
};

struct DetectionResult {
  DetectionStatus status = DetectionStatus::kClear;
  /// The large obstacle (kLargeObstacle) or the last obstacle met (kPassable).
  ObstacleAnalysis obstacle;
  Vec3 collision_point = Vec3::Zero();   ///< first occupied sample of that obstacle [m]
  double collision_time = 0.0;           ///< core time of that sample [s]
  double checked_length = 0.0;           ///< arc length walked [m]
  int samples = 0;                       ///< detect points evaluated
  int obstacles_skipped = 0;             ///< passable or small obstacles jumped
  double compute_time_ms = 0.0;          ///< wall time of the call [ms]
};

/// Result of the boundary search's local step.
struct BoundaryPointResult {
  bool found = false;                    ///< free neighbours near the endpoint
  Vec3 boundary_point = Vec3::Zero();    ///< p_b: centre of the free neighbours [m]
  bool obstacle_seen = false;            ///< the own map holds the obstacle near the endpoint
  Vec3 principal_direction = Vec3::Zero();  ///< of the own OFs (when obstacle_seen), oriented along the search direction
  Vec3 endpoint = Vec3::Zero();          ///< own extreme along the search direction (when obstacle_seen)
  ObstacleAnalysis analysis;             ///< the full analysis (when obstacle_seen)
};

class LargeObstacleDetector {
 public:
  /// @throws ConfigError for an invalid config.
  explicit LargeObstacleDetector(const DetectorConfig& config = {});

  /// Allocate (and touch) the work buffers for maps of `map`'s resolution
  /// now, so the first analysis in flight does not pay for them (~4 ms on
  /// a 0.1 m map, 40x a warm analysis). Optional; idempotent.
  void reserve(const map::OccupancyMap& map);

  /// Alg. 1 on `core` from time `now` (clamped to its domain).
  DetectionResult detect(const map::OccupancyMap& map, const spline::UniformBSpline& core, double now);

  /// Analyse the obstacle region holding the occupied point `seed` (raw).
  /// verdict kNone when `seed` is not occupied.
  ObstacleAnalysis analyze(const map::OccupancyMap& map, const Vec3& seed);

  /// Boundary search, local step (section III-B): near `endpoint` (received
  /// p_e), find the obstacle in the own map, follow it to its end along
  /// `direction` and look for free neighbours there. When the own map does
  /// not hold the obstacle near the endpoint but the endpoint's
  /// surroundings are free, those free cells are the free neighbours.
  BoundaryPointResult find_boundary_point(const map::OccupancyMap& map, const Vec3& endpoint,
                                          const Vec3& direction);

  const DetectorConfig& config() const noexcept { return config_; }

 private:
  struct EndSlab {
    int free = 0, unknown = 0, occupied = 0;
    Vec3 free_sum = Vec3::Zero();
  };
  const map::VoxelGrid* grid_ = nullptr;  ///< fast path (set by prepare_window)
  bool prepare_window(const map::OccupancyMap& map, const Vec3& seed);
  /// Raw state of window cell (dx, dy, dz): read straight from a VoxelGrid
  /// on the same grid (same result as map.raw_state(cell_center(...)),
  /// without the virtual call and the point-to-index arithmetic).
  map::CellState window_raw_state(const map::OccupancyMap& map, int dx, int dy, int dz) const;
  int window_index(int dx, int dy, int dz) const noexcept {
    return ((dz + hz_ + 1) * wx_ + (dy + hr_ + 1)) * wx_ + (dx + hr_ + 1);
  }
  Vec3 cell_center(int dx, int dy, int dz) const noexcept;
  bool region_contains(const Vec3& p) const noexcept;
  EndSlab inspect_slab(const map::OccupancyMap& map, double t_end, double sign, double lat_lo,
                       double lat_hi) const;

  DetectorConfig config_;
  // Dense window around the seed cell.
  double res_ = 0.0;
  Vec3 origin_ = Vec3::Zero();     ///< lattice origin (the map's bounds().min())
  Eigen::Vector3i seed_cell_ = Eigen::Vector3i::Zero();
  int hr_ = 0, hz_ = 0, wx_ = 0, wz_ = 0;
  /// stamp << 4 | class (0 free, 1 occupied, 2 unknown) | 8 (in region);
  /// a cell is classified in this analysis when its stamp == stamp_value_.
  /// Lazily mapped zero pages: an analysis touches the cells near the
  /// obstacle, seldom the whole window (371 000 cells, 1.5 MB, at the
  /// defaults and a 0.1 m map), and zero-filling it at once cost 3.5 % of
  /// a 64-drone trial (64 windows each).
  memory::ZeroedArray<std::uint32_t> cell_;
  std::uint32_t stamp_value_ = 0;
  void next_stamp();
  std::vector<std::int32_t> queue_;
  std::vector<std::int32_t> region_;
  std::vector<double> px_, py_;  ///< horizontal positions of the OFs [m]
  // PCA frame of the last analysis.
  Vec2 centroid_ = Vec2::Zero();
  Vec2 dir_ = Vec2::UnitX();
  double band_z_ = 0.0;
};

}  // namespace vcore::obstacle
