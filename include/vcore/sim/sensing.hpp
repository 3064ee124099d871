#pragma once
/// @file sensing.hpp
/// The simulated forward depth camera (scenario section `sensor`): each drone's map
/// starts unknown and fills only through rays cast analytically against the
/// true shapes of the World and inserted into that drone's own voxel grid.
///
/// Ray pattern. Rays are spread uniformly in angle: columns at azimuth
/// alpha_j in [-fov_h/2, fov_h/2] and, in each column, rows at elevation in
/// [-beta(alpha), beta(alpha)] with tan(beta(alpha)) = tan(fov_v/2) cos(alpha),
/// which is exactly the frustum of a pinhole camera of that field of view.
/// The angular step defaults to `ray_spacing_cells` map cells at full range
/// (default 3 cells: 0.06 rad = 3.4 deg for 0.1 m cells and 5 m range, about
/// 450 rays a frame; scenario key sensor.ray_spacing_cells). Reasoning for 3
/// rather than 1 cell: cost (bench_sim: one frame costs about 0.18 ms CPU at 3
/// cells, 0.34 ms at 2, with near-field thinning) against the simulator's
/// target of 20x real time (docs/performance.md, "Simulator speed"; 4 drones
/// x 15 Hz = 60 frames per simulated second);
/// obstacles stay hit: the thinnest obstacle of the experiments (0.5 m across,
/// a 0.25 m trunk) gets >= 1 ray per row at full range and more when nearer;
/// free space is cleared completely within range / ray_spacing_cells of the
/// camera (1.7 m), and as the drone approaches, the far lattice of rays sweeps
/// over the cells it missed.
/// Range is Euclidean distance from the camera centre.
///
/// Bounds: the floor and ceiling (and the other faces of World::bounds) are
/// not obstacles; a ray leaving the bounds clears free space up to the bounds
/// face and marks nothing beyond it. A ray reaching `range` without hitting
/// anything clears free space only.
#include <vector>

#include "vcore/core/types.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

struct DepthCameraConfig {
  double fov_h_deg = 87.0;  ///< horizontal field of view [deg], in (0, 180)
  double fov_v_deg = 58.0;  ///< vertical field of view [deg], in (0, 180)
  double range = 5.0;       ///< max depth (Euclidean) [m], > 0
  double rate_hz = 15.0;    ///< frame rate [Hz], > 0 (the caller schedules frames; see period())
  /// Angular step between neighbouring rays [rad]; 0 = automatic:
  /// ray_spacing_cells * resolution / range.
  double angular_step = 0.0;
  double ray_spacing_cells = 3.0;  ///< used by the automatic step, > 0
  double resolution = 0.1;         ///< map cell size the automatic step refers to [m], > 0
  /// Near-field thinning: near the camera neighbouring rays cross the same
  /// cells, so only every 2^l-th ray (in both directions) clears free space
  /// in [c / 2^(l+1), c / 2^l] (l = 1, 2, 3; every 8th ray from the camera
  /// out), c = resolution / step the distance within which neighbouring
  /// rays are one cell apart. Every ray still marks its hit cell. The rays
  /// that clear then stay at most one cell apart everywhere within c: the
  /// same cells are cleared as without thinning, with fewer writes.
  bool near_thinning = true;
  /// From the scenario's `sensor` block and the map resolution.
  static DepthCameraConfig from(const SensorSpec& s, double map_resolution);
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// Counters of one frame.
struct SenseResult {
  int rays = 0;            ///< rays cast
  int hits = 0;            ///< rays that ended on an obstacle surface
  int shapes_in_range = 0; ///< shapes that passed the range prefilter
};

/// Camera yaw facing the direction of flight: atan2(vy, vx) of the velocity,
/// or `previous_yaw` while the horizontal speed is below `min_speed` [m/s]
/// (hovering keeps the previous heading). Pitch is always 0.
double camera_yaw(const Vec3& velocity, double previous_yaw, double min_speed = 0.1);

/// One drone's depth camera. Holds precomputed ray directions and scratch
/// space: sense() does not allocate once it has seen the largest world.
/// Not thread-safe per instance; use one camera per drone (or per thread).
class DepthCamera {
 public:
  explicit DepthCamera(const DepthCameraConfig& config);

  /// Cast every ray from `position` (camera centre) at heading `yaw` [rad]
  /// (pitch 0) against `world` and insert it into `map`
  /// (map::VoxelGrid::insert_ray). A position outside world.bounds() senses
  /// nothing.
  SenseResult sense(const World& world, const Vec3& position, double yaw, map::VoxelGrid& map);

  /// Time between frames [s] = 1 / rate_hz.
  double period() const noexcept { return 1.0 / config_.rate_hz; }
  int ray_count() const noexcept { return ray_count_; }
  int column_count() const noexcept { return static_cast<int>(columns_.size()); }
  const DepthCameraConfig& config() const noexcept { return config_; }

 private:
  struct Column {
    double azimuth;    ///< relative to the camera heading [rad]
    int first, count;  ///< rows: elevations_[first .. first + count)
  };
  /// Horizontal interval of the column's half-line inside one shape's footprint.
  struct Span {
    double s_in, s_out;  ///< horizontal distance [m]
    double z_lo, z_hi;   ///< the shape's vertical extent [m]
  };
  DepthCameraConfig config_;
  std::vector<Column> columns_;
  std::vector<double> sin_el_, cos_el_;  ///< per row of every column
  std::vector<double> start_;            ///< distance where each ray starts clearing [m]
  int ray_count_ = 0;
  // scratch
  std::vector<int> near_cyl_, near_box_;
  std::vector<Span> spans_;
};

}  // namespace vcore::sim
