#pragma once
/// @file voxel_grid.hpp
/// A dense 3-state voxel grid with inflation: the simulator's default map
/// and a fast map for integrators with a bounded flight volume.
/// (Declarations fixed by the project lead; implementation in src/map.)
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>
#include <vector>

#include "vcore/map/occupancy_map.hpp"

namespace vcore::map {

namespace detail {
/// Cell storage of a VoxelGrid: n zero-initialised values from calloc, so
/// that the pages of a large grid that are never written cost neither time
/// nor memory (the system maps them on first touch). Copyable.
template <class T>
class ZeroedCells {
 public:
  ZeroedCells() = default;
  ZeroedCells(const ZeroedCells& o) {
    reset(o.n_);
    if (o.n_ > 0) std::memcpy(p_, o.p_, o.n_ * sizeof(T));
  }
  ZeroedCells(ZeroedCells&& o) noexcept : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  ZeroedCells& operator=(ZeroedCells o) noexcept {
    std::swap(p_, o.p_);
    std::swap(n_, o.n_);
    return *this;
  }
  ~ZeroedCells() { std::free(p_); }
  /// n values, all zero (fresh pages; the old contents are released).
  void reset(std::size_t n) {
    std::free(p_);
    p_ = nullptr;
    n_ = 0;
    if (n == 0) return;
    p_ = static_cast<T*>(std::calloc(n, sizeof(T)));
    if (p_ == nullptr) throw std::bad_alloc();
    n_ = n;
  }
  std::size_t size() const noexcept { return n_; }
  bool empty() const noexcept { return n_ == 0; }
  T* data() noexcept { return p_; }
  const T* data() const noexcept { return p_; }
  T& operator[](std::size_t i) noexcept { return p_[i]; }
  const T& operator[](std::size_t i) const noexcept { return p_[i]; }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};
}  // namespace detail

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

  /// Grid index helpers (row-major x fastest). Index of the cell holding p,
  /// or -1 outside.
  std::int64_t index_of(const Vec3& p) const;
  Vec3 center_of(std::int64_t index) const;
  Eigen::Vector3i dims() const noexcept { return dims_; }
  /// Number of cells in each state (raw). O(cells): for tests and debugging.
  std::int64_t count(CellState s) const;

  /// Total number of cells (dims().prod()).
  std::int64_t cell_count() const noexcept { return static_cast<std::int64_t>(raw_.size()); }
  /// Inflated / raw state of a cell by index (precondition: 0 <= index < cell_count()).
  CellState state_of(std::int64_t index) const noexcept {
    const auto i = static_cast<std::size_t>(index);
    if (raw_[i] == kOccupiedCode || (!inflated_.empty() && inflated_[i] != 0)) return CellState::kOccupied;
    return decode(raw_[i]);
  }
  CellState raw_state_of(std::int64_t index) const noexcept {
    return decode(raw_[static_cast<std::size_t>(index)]);
  }
  /// Number of cell offsets in the inflation sphere (1 when inflation < resolution / 2).
  std::size_t inflation_offset_count() const noexcept { return inflation_offsets_.size(); }

 private:
  void inflate_around(std::int64_t idx);
  void deflate_around(std::int64_t idx);
  void rebuild_inflation();
  void set_cell(std::int64_t idx, CellState s);
  double inv_resolution_ = 10.0;
  Vec3 extent_cells_ = Vec3::Zero();  ///< bounds size in cells (not rounded)
  std::vector<std::int64_t> inflation_linear_;  ///< inflation_offsets_ as index deltas
  int inflation_reach_ = 0;                     ///< max |offset| component [cells]
  VoxelGridConfig config_;
  Eigen::Vector3i dims_;
  /// Stored cell codes: CellState XOR 2, so that the zero of fresh storage
  /// is kUnknown (kFree is 2, kOccupied 3).
  static constexpr std::uint8_t encode(CellState s) noexcept { return static_cast<std::uint8_t>(static_cast<unsigned>(s) ^ 2u); }
  static constexpr CellState decode(std::uint8_t c) noexcept { return static_cast<CellState>(c ^ 2u); }
  static constexpr std::uint8_t kUnknownCode = 0, kFreeCode = 2, kOccupiedCode = 3;
  detail::ZeroedCells<std::uint8_t> raw_;
  detail::ZeroedCells<std::uint16_t> inflated_;  ///< number of occupied cells within inflation
  std::vector<Eigen::Vector3i> inflation_offsets_;
};

}  // namespace vcore::map
