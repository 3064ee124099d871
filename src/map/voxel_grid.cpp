#include "vcore/map/voxel_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include "vcore/core/error.hpp"
#include "dda.hpp"

namespace vcore::map {

namespace {

constexpr double kMaxCells = 2147483648.0;  // 2^31
constexpr double kMaxInflationCells = 24.0;

std::string box_text(const Box3& b) {
  std::ostringstream os;
  os.precision(17);
  os << "min (" << b.min().transpose() << ") max (" << b.max().transpose() << ")";
  return os.str();
}

/// Cells per axis: the bounds rounded up to whole cells (a sliver below
/// 1e-6 cell is not rounded up).
Eigen::Vector3d dims_of(const VoxelGridConfig& c) {
  const Vec3 ext = (c.bounds.max() - c.bounds.min()) / c.resolution;
  Vec3 d;
  for (int a = 0; a < 3; ++a) d[a] = std::max(1.0, std::ceil(ext[a] - 1e-6));
  return d;
}

}  // namespace

void VoxelGridConfig::validate() const {
  require(std::isfinite(resolution) && resolution > 0.0, "VoxelGridConfig.resolution", resolution,
          "must be finite and > 0");
  require(std::isfinite(inflation) && inflation >= 0.0, "VoxelGridConfig.inflation", inflation,
          "must be finite and >= 0");
  const bool finite = bounds.min().allFinite() && bounds.max().allFinite();
  if (!finite || !(bounds.min().array() < bounds.max().array()).all())
    throw ConfigError("VoxelGridConfig.bounds",
                      "invalid value " + box_text(bounds) + " (must be finite with min < max on every axis)");
  const Vec3 d = dims_of(*this);
  const double cells = d.prod();
  if (!(cells <= kMaxCells)) {
    std::ostringstream os;
    os.precision(17);
    os << "bounds " << box_text(bounds) << " at resolution " << resolution << " m need " << d[0] << " x "
       << d[1] << " x " << d[2] << " = " << cells
       << " cells, more than the 2^31 a VoxelGrid allows (raise the resolution or shrink the bounds)";
    throw ConfigError("VoxelGridConfig.resolution", os.str());
  }
  // The sphere of radius 24 cells has < 2^16 cells, so the uint16 counters cannot overflow.
  const double k = inflation / resolution;
  if (k > kMaxInflationCells)
    throw ConfigError("VoxelGridConfig.inflation",
                      "invalid value " + vcore::detail::to_text(inflation) + " (inflation / resolution = " +
                          vcore::detail::to_text(k) + " cells; at most 24 cells are supported)");
}

VoxelGrid::VoxelGrid(const VoxelGridConfig& config) : config_(config) {
  config_.validate();
  const Vec3 d = dims_of(config_);
  dims_ = d.cast<int>();
  cell_count_ = static_cast<std::int64_t>(d.prod());
  inv_resolution_ = 1.0 / config_.resolution;
  extent_cells_ = (config_.bounds.max() - config_.bounds.min()) * inv_resolution_;
  static_assert(encode(CellState::kUnknown) == kUnknownCode && encode(CellState::kFree) == kFreeCode &&
                    encode(CellState::kOccupied) == kOccupiedCode,
                "cell codes");
  // Bricks of 4^3 cells, row-major; a cell's slot is the sum of one term per axis.
  constexpr int side = 1 << kBrickShift, mask = side - 1;
  const std::int64_t brick = std::int64_t(side) * side * side;
  std::int64_t nb[3];
  for (int a = 0; a < 3; ++a) nb[a] = (dims_[a] + mask) >> kBrickShift;
  slot_x_.resize(static_cast<std::size_t>(dims_[0]));
  slot_y_.resize(static_cast<std::size_t>(dims_[1]));
  slot_z_.resize(static_cast<std::size_t>(dims_[2]));
  for (int x = 0; x < dims_[0]; ++x) slot_x_[static_cast<std::size_t>(x)] = (x >> kBrickShift) * brick + (x & mask);
  for (int y = 0; y < dims_[1]; ++y)
    slot_y_[static_cast<std::size_t>(y)] = (y >> kBrickShift) * brick * nb[0] + (y & mask) * side;
  for (int z = 0; z < dims_[2]; ++z)
    slot_z_[static_cast<std::size_t>(z)] = (z >> kBrickShift) * brick * nb[0] * nb[1] + (z & mask) * side * side;
  raw_.reset(static_cast<std::size_t>(brick * nb[0] * nb[1] * nb[2]));  // all kUnknown

  // Offsets whose cell centre lies within the inflation radius of the
  // centre of the occupied cell (including the cell itself).
  const int reach = static_cast<int>(std::floor(config_.inflation * inv_resolution_ + 1e-9));
  const double r2 = config_.inflation * config_.inflation * inv_resolution_ * inv_resolution_ + 1e-9;
  for (int z = -reach; z <= reach; ++z)
    for (int y = -reach; y <= reach; ++y)
      for (int x = -reach; x <= reach; ++x)
        if (double(x) * x + double(y) * y + double(z) * z <= r2) inflation_offsets_.emplace_back(x, y, z);
  inflation_reach_ = reach;
  if (inflation_offsets_.size() > 1) inflated_.reset(raw_.size());
}

bool VoxelGrid::cell_of(const Vec3& p, int& x, int& y, int& z) const {
  const Vec3 g = (p - config_.bounds.min()) * inv_resolution_;
  // Negated comparisons so that NaN lands outside.
  if (!(g[0] >= 0.0 && g[1] >= 0.0 && g[2] >= 0.0 && g[0] <= extent_cells_[0] &&
        g[1] <= extent_cells_[1] && g[2] <= extent_cells_[2]))
    return false;
  x = std::min(static_cast<int>(g[0]), dims_[0] - 1);
  y = std::min(static_cast<int>(g[1]), dims_[1] - 1);
  z = std::min(static_cast<int>(g[2]), dims_[2] - 1);
  return true;
}

std::int64_t VoxelGrid::index_of(const Vec3& p) const {
  int x, y, z;
  if (!cell_of(p, x, y, z)) return -1;
  return x + std::int64_t(dims_[0]) * (y + std::int64_t(dims_[1]) * z);
}

Vec3 VoxelGrid::center_of(std::int64_t index) const {
  const std::int64_t nx = dims_[0], nxy = nx * dims_[1];
  const std::int64_t z = index / nxy, rem = index - z * nxy;
  const std::int64_t y = rem / nx, x = rem - y * nx;
  return config_.bounds.min() +
         config_.resolution * Vec3(double(x) + 0.5, double(y) + 0.5, double(z) + 0.5);
}

CellState VoxelGrid::state(const Vec3& p) const {
  int x, y, z;
  return cell_of(p, x, y, z) ? state_of_slot(slot(x, y, z)) : CellState::kUnknown;
}

CellState VoxelGrid::raw_state(const Vec3& p) const {
  int x, y, z;
  return cell_of(p, x, y, z) ? decode(raw_[slot(x, y, z)]) : CellState::kUnknown;
}

std::int64_t VoxelGrid::count(CellState s) const {
  const std::uint8_t code = encode(s);
  const auto n = static_cast<std::int64_t>(std::count(raw_.data(), raw_.data() + raw_.size(), code));
  // Padding cells hold the code of the last fill().
  return code == padding_code_ ? n - (static_cast<std::int64_t>(raw_.size()) - cell_count_) : n;
}

void VoxelGrid::inflate_around(int x, int y, int z, int delta) {
  if (inflated_.empty()) return;
  std::uint16_t* c = inflated_.data();
  const int r = inflation_reach_;
  const auto u = static_cast<std::uint16_t>(delta);  // +1 or -1 (mod 2^16)
  if (x >= r && y >= r && z >= r && x + r < dims_[0] && y + r < dims_[1] && z + r < dims_[2]) {
    for (const Eigen::Vector3i& o : inflation_offsets_) c[slot(x + o[0], y + o[1], z + o[2])] += u;
    return;
  }
  for (const Eigen::Vector3i& o : inflation_offsets_) {
    const int a = x + o[0], b = y + o[1], cz = z + o[2];
    if (a < 0 || b < 0 || cz < 0 || a >= dims_[0] || b >= dims_[1] || cz >= dims_[2]) continue;
    c[slot(a, b, cz)] += u;
  }
}

void VoxelGrid::rebuild_inflation() {
  if (inflated_.empty()) return;
  inflated_.reset(inflated_.size());
  for (int z = 0; z < dims_[2]; ++z)
    for (int y = 0; y < dims_[1]; ++y)
      for (int x = 0; x < dims_[0]; ++x)
        if (raw_[slot(x, y, z)] == kOccupiedCode) inflate_around(x, y, z, +1);
}

void VoxelGrid::set_cell(int x, int y, int z, CellState s) {
  std::uint8_t& c = raw_[slot(x, y, z)];
  const std::uint8_t code = encode(s);
  if (c == code) return;
  if (c == kOccupiedCode) inflate_around(x, y, z, -1);
  c = code;
  if (code == kOccupiedCode) inflate_around(x, y, z, +1);
}

void VoxelGrid::fill(CellState s) {
  if (s == CellState::kUnknown)
    raw_.reset(raw_.size());  // fresh zero pages
  else
    std::memset(raw_.data(), encode(s), raw_.size());
  padding_code_ = encode(s);
  if (s == CellState::kOccupied)
    rebuild_inflation();
  else if (!inflated_.empty())
    inflated_.reset(inflated_.size());
}

void VoxelGrid::set_occupied(const Vec3& p) {
  int x, y, z;
  if (cell_of(p, x, y, z)) set_cell(x, y, z, CellState::kOccupied);
}

void VoxelGrid::set_free(const Vec3& p) {
  int x, y, z;
  if (cell_of(p, x, y, z)) set_cell(x, y, z, CellState::kFree);
}

void VoxelGrid::insert_ray(const Vec3& origin, const Vec3& end, bool end_is_hit) {
  if (!origin.allFinite() || !end.allFinite()) return;
  const Vec3 g0 = (origin - config_.bounds.min()) * inv_resolution_;
  const Vec3 g1 = (end - config_.bounds.min()) * inv_resolution_;
  detail::Clip clip;
  if (!detail::clip_segment(g0, g1, extent_cells_, clip)) return;
  const bool end_inside = clip.t1 >= 1.0;
  // Free space: unknown cells become free, free and occupied ones stay.
  std::uint8_t* raw = raw_.data();
  const std::int64_t* sx = slot_x_.data();
  const std::int64_t* sy = slot_y_.data();
  const std::int64_t* sz = slot_z_.data();
  detail::walk_indices(g0, g1, clip, dims_, [&](std::int64_t, int x, int y, int z, bool last) {
    if (last && end_inside) {
      if (end_is_hit) set_cell(x, y, z, CellState::kOccupied);
      return;
    }
    std::uint8_t& c = raw[sx[x] + sy[y] + sz[z]];
    if (c == kUnknownCode) c = kFreeCode;
  });
}

void VoxelGrid::insert_point_cloud(const Vec3& origin, const Vec3List& points, double max_range) {
  if (!origin.allFinite() || !(max_range > 0.0)) return;
  for (const Vec3& p : points) {
    if (!p.allFinite()) continue;
    const Vec3 d = p - origin;
    const double n = d.norm();
    if (n <= max_range)
      insert_ray(origin, p, true);
    else
      insert_ray(origin, origin + d * (max_range / n), false);
  }
}

RayHit VoxelGrid::raycast(const Vec3& from, const Vec3& to, bool unknown_is_free) const {
  RayHit r;
  r.point = to;
  r.distance = (to - from).norm();
  if (!from.allFinite() || !to.allFinite()) {
    r.hit = true;
    r.state = CellState::kUnknown;
    r.point = from;
    r.distance = 0.0;
    return r;
  }
  const Vec3 g0 = (from - config_.bounds.min()) * inv_resolution_;
  const Vec3 g1 = (to - config_.bounds.min()) * inv_resolution_;
  detail::Clip clip;
  const bool inside = detail::clip_segment(g0, g1, extent_cells_, clip);
  if (!unknown_is_free && (!inside || clip.t0 > 0.0)) {
    // The ray starts outside the map: outside is unknown.
    r.hit = true;
    r.state = CellState::kUnknown;
    r.point = from;
    r.distance = 0.0;
    return r;
  }
  if (!inside) return r;
  const std::int64_t nx = dims_[0], nxy = nx * dims_[1];
  const std::uint8_t* raw = raw_.data();
  const std::uint16_t* infl = inflated_.empty() ? nullptr : inflated_.data();
  std::int64_t hit_idx = -1;
  CellState hit_state = CellState::kFree;
  detail::walk_cells(g0, g1, clip, dims_, [&](const Eigen::Vector3i& c, bool) {
    const std::size_t i = slot(c[0], c[1], c[2]);
    CellState s = decode(raw[i]);
    if (infl && infl[i]) s = CellState::kOccupied;
    if (s == CellState::kFree || (unknown_is_free && s == CellState::kUnknown)) return true;
    hit_idx = c[0] + nx * c[1] + nxy * c[2];
    hit_state = s;
    return false;
  });
  if (hit_idx >= 0) {
    r.hit = true;
    r.state = hit_state;
    r.point = center_of(hit_idx);
    r.distance = (r.point - from).norm();
    return r;
  }
  if (!unknown_is_free && clip.t1 < 1.0) {
    // Leaves the map before `to`: the cell just outside (same lattice) is unknown.
    const Vec3 d = to - from;
    const Vec3 q = from + clip.t1 * d + d.normalized() * (1e-6 * config_.resolution);
    const Vec3 lo = config_.bounds.min();
    r.hit = true;
    r.state = CellState::kUnknown;
    for (int a = 0; a < 3; ++a)
      r.point[a] = lo[a] + (std::floor((q[a] - lo[a]) * inv_resolution_) + 0.5) * config_.resolution;
    r.distance = (r.point - from).norm();
  }
  return r;
}

}  // namespace vcore::map
