#pragma once
/// @file voxel_grid.hpp
/// A dense 3-state voxel grid with inflation: the simulator's default map
/// and a fast map for integrators with a bounded flight volume.
/// (Declarations fixed by the project lead; implementation in src/map.)
#include <cstdint>
#include <vector>

#include "vcore/core/zeroed_memory.hpp"
#include "vcore/map/occupancy_map.hpp"

namespace vcore::map {

struct VoxelGridConfig {
  Box3 bounds = Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3));  ///< covered volume [m]
  double resolution = 0.1;  ///< cell edge [m], > 0
  double inflation = 0.0;   ///< radius added around occupied cells by state() [m], >= 0
  /// Validate; throws ConfigError naming the field.
  void validate() const;
};

class VoxelGrid final : public OccupancyMap {
 public:
  /// Every cell starts kUnknown.
  explicit VoxelGrid(const VoxelGridConfig& config);

  // OccupancyMap
  CellState state(const Vec3& p) const override;
  CellState raw_state(const Vec3& p) const override;
  double resolution() const override { return config_.resolution; }
  Box3 bounds() const override { return config_.bounds; }
  /// 3-D DDA (Amanatides-Woo). The hit point is the centre of the first
  /// non-free (inflated) cell, the cells of `from` and `to` included. A ray
  /// that starts outside bounds() hits kUnknown at `from` (distance 0) unless
  /// `unknown_is_free`; one that leaves bounds() hits the kUnknown cell just
  /// outside (on the grid's lattice).
  RayHit raycast(const Vec3& from, const Vec3& to, bool unknown_is_free = false) const override;
  double inflation() const override { return config_.inflation; }

  const VoxelGridConfig& config() const noexcept { return config_; }

  /// Set every cell to `s` (e.g. kFree for a fully known empty world).
  void fill(CellState s);
  /// Mark the cell holding p (ignored outside bounds).
  void set_occupied(const Vec3& p);
  void set_free(const Vec3& p);
  /// Depth ray: cells from `origin` up to (not including) `end` become free
  /// unless occupied already (occupied cells are kept: the simulated world
  /// is static); when `end_is_hit`, the cell of `end` becomes occupied.
  void insert_ray(const Vec3& origin, const Vec3& end, bool end_is_hit);
  /// A point cloud seen from `origin`: every point is a hit; points farther
  /// than `max_range` only clear free space up to max_range.
  void insert_point_cloud(const Vec3& origin, const Vec3List& points, double max_range);

  /// Cell ids (row-major, x fastest): the id of the cell holding p, or -1
  /// outside. Ids name cells; they are not the storage order (below).
  std::int64_t index_of(const Vec3& p) const;
  Vec3 center_of(std::int64_t index) const;
  Eigen::Vector3i dims() const noexcept { return dims_; }
  /// Number of cells in each state (raw). O(cells): for tests and debugging.
  std::int64_t count(CellState s) const;

  /// Total number of cells (dims().prod()).
  std::int64_t cell_count() const noexcept { return cell_count_; }
  /// Inflated / raw state of a cell by id (precondition: 0 <= index < cell_count()).
  CellState state_of(std::int64_t index) const noexcept { return state_of_slot(slot_of_id(index)); }
  CellState raw_state_of(std::int64_t index) const noexcept { return decode(raw_[slot_of_id(index)]); }
  /// Inflated / raw state of the cell (x, y, z) of the grid (precondition:
  /// 0 <= x < dims().x(), and so on): the fast read for searches that walk
  /// the grid's own lattice.
  CellState cell_state(int x, int y, int z) const noexcept { return state_of_slot(slot(x, y, z)); }
  CellState raw_cell_state(int x, int y, int z) const noexcept { return decode(raw_[slot(x, y, z)]); }
  /// Number of cell offsets in the inflation sphere (1 when inflation < resolution / 2).
  std::size_t inflation_offset_count() const noexcept { return inflation_offsets_.size(); }

 private:
  // Storage: bricks of 4 x 4 x 4 cells, 64 one-byte codes (one cache line)
  // each, bricks row-major. A ray, a search's neighbourhood or a window
  // meets a few bricks instead of a row of cells per cell in y and z
  // (docs/performance.md). The slot of cell (x, y, z) is
  // slot_x_[x] + slot_y_[y] + slot_z_[z]; the grid is padded to whole
  // bricks, and padding cells are written by fill() only.
  static constexpr int kBrickShift = 2;  ///< bricks of 2^2 = 4 cells a side
  std::size_t slot(int x, int y, int z) const noexcept {
    return static_cast<std::size_t>(slot_x_[static_cast<std::size_t>(x)] + slot_y_[static_cast<std::size_t>(y)] +
                                    slot_z_[static_cast<std::size_t>(z)]);
  }
  std::size_t slot_of_id(std::int64_t id) const noexcept {
    const std::int64_t nx = dims_[0], nxy = nx * dims_[1];
    const std::int64_t z = id / nxy, rem = id - z * nxy, y = rem / nx;
    return slot(static_cast<int>(rem - y * nx), static_cast<int>(y), static_cast<int>(z));
  }
  CellState state_of_slot(std::size_t i) const noexcept {
    if (raw_[i] == kOccupiedCode || (!inflated_.empty() && inflated_[i] != 0)) return CellState::kOccupied;
    return decode(raw_[i]);
  }
  /// Cell coordinates of p; false outside.
  bool cell_of(const Vec3& p, int& x, int& y, int& z) const;
  void inflate_around(int x, int y, int z, int delta);
  void rebuild_inflation();
  void set_cell(int x, int y, int z, CellState s);
  double inv_resolution_ = 10.0;
  Vec3 extent_cells_ = Vec3::Zero();  ///< bounds size in cells (not rounded)
  int inflation_reach_ = 0;           ///< max |offset| component [cells]
  VoxelGridConfig config_;
  Eigen::Vector3i dims_;
  std::int64_t cell_count_ = 0;
  std::vector<std::int64_t> slot_x_, slot_y_, slot_z_;  ///< slot of a cell = the sum of its three
  /// Stored cell codes: CellState XOR 2, so that the zero of fresh storage
  /// is kUnknown (kFree is 2, kOccupied 3).
  static constexpr std::uint8_t encode(CellState s) noexcept { return static_cast<std::uint8_t>(static_cast<unsigned>(s) ^ 2u); }
  static constexpr CellState decode(std::uint8_t c) noexcept { return static_cast<CellState>(c ^ 2u); }
  static constexpr std::uint8_t kUnknownCode = 0, kFreeCode = 2, kOccupiedCode = 3;
  std::uint8_t padding_code_ = kUnknownCode;  ///< the code of every padding cell (the last fill())
  memory::ZeroedArray<std::uint8_t> raw_;  ///< cell codes (zeroed_memory.hpp: lazily mapped)
  memory::ZeroedArray<std::uint16_t> inflated_;  ///< number of occupied cells within inflation (same slots)
  std::vector<Eigen::Vector3i> inflation_offsets_;
};

}  // namespace vcore::map
