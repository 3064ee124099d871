// Large-obstacle detection (paper section III-A, Alg. 1); see the header.
#include "vcore/obstacle/detector.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>

#include "vcore/core/error.hpp"

namespace vcore::obstacle {

namespace {
constexpr std::uint8_t kFreeCls = 0;
constexpr std::uint8_t kOccCls = 1;
constexpr std::uint8_t kUnknownCls = 2;
constexpr std::uint8_t kRegionFlag = 8;
constexpr double kFaceEps = 1e-6;  ///< fraction of a cell: "on a face"

std::uint8_t cls_of(map::CellState s) {
  switch (s) {
    case map::CellState::kFree: return kFreeCls;
    case map::CellState::kOccupied: return kOccCls;
    default: return kUnknownCls;
  }
}
}  // namespace

const char* to_string(DetectionStatus s) noexcept {
  switch (s) {
    case DetectionStatus::kClear: return "clear";
    case DetectionStatus::kPassable: return "passable";
    case DetectionStatus::kLargeObstacle: return "large_obstacle";
    case DetectionStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}
std::ostream& operator<<(std::ostream& os, DetectionStatus s) { return os << to_string(s); }

const char* to_string(ObstacleVerdict v) noexcept {
  switch (v) {
    case ObstacleVerdict::kNone: return "none";
    case ObstacleVerdict::kFreeNeighbors: return "free_neighbors";
    case ObstacleVerdict::kSmall: return "small";
    case ObstacleVerdict::kLarge: return "large";
  }
  return "unknown";
}
std::ostream& operator<<(std::ostream& os, ObstacleVerdict v) { return os << to_string(v); }

void DetectorConfig::validate() const {
  require(std::isfinite(step) && step > 0.0, "DetectorConfig.step", step, "must be finite and > 0");
  require(std::isfinite(large_threshold) && large_threshold > 0.0, "DetectorConfig.large_threshold",
          large_threshold, "must be finite and > 0");
  require(std::isfinite(horizon), "DetectorConfig.horizon", horizon, "must be finite (<= 0: whole core)");
  require(std::isfinite(region_radius) && region_radius > 0.0, "DetectorConfig.region_radius", region_radius,
          "must be finite and > 0");
  require(std::isfinite(band_half_height) && band_half_height >= 0.0, "DetectorConfig.band_half_height",
          band_half_height, "must be finite and >= 0");
  require(max_region_cells > 0, "DetectorConfig.max_region_cells", max_region_cells, "must be > 0");
  require(std::isfinite(free_neighbor_depth) && free_neighbor_depth > 0.0, "DetectorConfig.free_neighbor_depth",
          free_neighbor_depth, "must be finite and > 0");
  require(min_free_neighbors >= 1, "DetectorConfig.min_free_neighbors", min_free_neighbors, "must be >= 1");
  require(min_free_fraction >= 0.0 && min_free_fraction <= 1.0, "DetectorConfig.min_free_fraction",
          min_free_fraction, "must be in [0, 1]");
  require(std::isfinite(end_slice) && end_slice > 0.0, "DetectorConfig.end_slice", end_slice,
          "must be finite and > 0");
  require(std::isfinite(free_neighbor_reach), "DetectorConfig.free_neighbor_reach", free_neighbor_reach,
          "must be finite");
  require(std::isfinite(boundary_search_radius) && boundary_search_radius > 0.0,
          "DetectorConfig.boundary_search_radius", boundary_search_radius, "must be finite and > 0");
}

LargeObstacleDetector::LargeObstacleDetector(const DetectorConfig& config) : config_(config) {
  config_.validate();
}

// ------------------------------------------------------------ window
void LargeObstacleDetector::reserve(const map::OccupancyMap& map) {
  const Box3 b = map.bounds();
  const Vec3 c = b.min().allFinite() && b.max().allFinite() ? Vec3(0.5 * (b.min() + b.max())) : Vec3::Zero();
  prepare_window(map, c);
  const std::size_t guess = std::min<std::size_t>(static_cast<std::size_t>(config_.max_region_cells), 1u << 16);
  queue_.reserve(guess);
  region_.reserve(guess);
  px_.reserve(guess);
  py_.reserve(guess);
}

bool LargeObstacleDetector::prepare_window(const map::OccupancyMap& map, const Vec3& seed) {
  const double res = map.resolution();
  if (!(res > 0.0) || !std::isfinite(res) || !seed.allFinite()) return false;
  res_ = res;
  origin_ = map.bounds().min();
  if (!origin_.allFinite()) origin_ = Vec3::Zero();
  grid_ = dynamic_cast<const map::VoxelGrid*>(&map);
  if (grid_ && (grid_->resolution() != res || grid_->bounds().min() != origin_)) grid_ = nullptr;
  const Vec3 c = ((seed - origin_) / res_).array().floor();
  seed_cell_ = c.cast<int>();
  hr_ = std::max(1, static_cast<int>(std::ceil(config_.region_radius / res_ - 1e-9)));
  hz_ = std::max(0, static_cast<int>(std::floor(config_.band_half_height / res_ + 1e-9)));
  wx_ = 2 * (hr_ + 1) + 1;
  wz_ = 2 * (hz_ + 1) + 1;
  const std::size_t n = static_cast<std::size_t>(wx_) * wx_ * wz_;
  if (cell_.size() != n) {
    cell_.reset(n);
    stamp_value_ = 0;
  }
  next_stamp();
  band_z_ = origin_.z() + (seed_cell_.z() + 0.5) * res_;
  return true;
}

map::CellState LargeObstacleDetector::window_raw_state(const map::OccupancyMap& map, int dx, int dy, int dz) const {
  if (grid_ == &map) {
    const Eigen::Vector3i g = seed_cell_ + Eigen::Vector3i(dx, dy, dz);
    const Eigen::Vector3i d = grid_->dims();
    // Interior cells only; the last layer keeps the exact bounds test of index_of().
    if (g.x() >= 0 && g.y() >= 0 && g.z() >= 0 && g.x() < d.x() - 1 && g.y() < d.y() - 1 && g.z() < d.z() - 1)
      return grid_->raw_cell_state(g.x(), g.y(), g.z());
  }
  return map.raw_state(cell_center(dx, dy, dz));
}

Vec3 LargeObstacleDetector::cell_center(int dx, int dy, int dz) const noexcept {
  return origin_ + (seed_cell_.cast<double>() + Vec3(dx + 0.5, dy + 0.5, dz + 0.5)) * res_;
}

void LargeObstacleDetector::next_stamp() {
  if (++stamp_value_ >= (1u << 28)) {  // wrapped: clear once
    cell_.reset(cell_.size());
    stamp_value_ = 1;
  }
}

bool LargeObstacleDetector::region_contains(const Vec3& p) const noexcept {
  if (cell_.empty() || !(res_ > 0.0)) return false;
  // A point on a cell face may belong to either cell (the map rounds its
  // own way): check both.
  const Vec3 f = (p - origin_) / res_;
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const double fl = std::floor(f[a]);
    const double frac = f[a] - fl;
    lo[a] = static_cast<int>(fl) - (frac < kFaceEps ? 1 : 0) - seed_cell_[a];
    hi[a] = static_cast<int>(fl) + (frac > 1.0 - kFaceEps ? 1 : 0) - seed_cell_[a];
  }
  for (int dz = lo[2]; dz <= hi[2]; ++dz)
    for (int dy = lo[1]; dy <= hi[1]; ++dy)
      for (int dx = lo[0]; dx <= hi[0]; ++dx) {
        if (std::abs(dx) > hr_ + 1 || std::abs(dy) > hr_ + 1 || std::abs(dz) > hz_ + 1) continue;
        const int i = window_index(dx, dy, dz);
        if ((cell_[i] >> 4) == stamp_value_ && (cell_[i] & kRegionFlag) != 0) return true;
      }
  return false;
}

LargeObstacleDetector::EndSlab LargeObstacleDetector::inspect_slab(const map::OccupancyMap& map, double t_end,
                                                                   double sign, double lat_lo,
                                                                   double lat_hi) const {
  EndSlab s;
  const int depth = std::max(1, static_cast<int>(std::lround(config_.free_neighbor_depth / res_)));
  const int lat_n = std::max(0, static_cast<int>(std::floor((lat_hi - lat_lo) / res_ + 1e-9)));
  const Vec2 perp(-dir_.y(), dir_.x());
  for (int k = 1; k <= depth; ++k) {
    const double t = t_end + sign * k * res_;
    for (int l = 0; l <= lat_n; ++l) {
      const double lat = lat_lo + l * res_;
      const Vec2 xy = centroid_ + t * dir_ + lat * perp;
      for (int dz = -hz_; dz <= hz_; ++dz) {
        const Vec3 p(xy.x(), xy.y(), band_z_ + dz * res_);
        switch (map.raw_state(p)) {
          case map::CellState::kFree:
            ++s.free;
            s.free_sum += p;
            break;
          case map::CellState::kOccupied: ++s.occupied; break;
          default: ++s.unknown; break;
        }
      }
    }
  }
  return s;
}

// ------------------------------------------------------------ analysis
ObstacleAnalysis LargeObstacleDetector::analyze(const map::OccupancyMap& map, const Vec3& seed) {
  ObstacleAnalysis a;
  a.seed = seed;
  if (!prepare_window(map, seed)) return a;
  // cell_[i] = stamp << 4 | class (| kRegionFlag): one load per visit.
  auto classify_idx = [&](int i, int nx, int ny, int nz) -> std::uint32_t& {
    std::uint32_t& c = cell_[i];
    if ((c >> 4) != stamp_value_) c = (stamp_value_ << 4) | cls_of(window_raw_state(map, nx, ny, nz));
    return c;
  };
  auto classify = [&](int dx, int dy, int dz) -> std::uint32_t& {
    return classify_idx(window_index(dx, dy, dz), dx, dy, dz);
  };
  // The seed may lie on a cell face and the map may round it into the
  // neighbouring cell: start from an occupied cell among those touching it.
  if ((classify(0, 0, 0) & 7) != kOccCls) {
    const Vec3 f = (seed - origin_) / res_ - seed_cell_.cast<double>();
    bool found = false;
    for (int dz = -1; dz <= 1 && !found; ++dz)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dx = -1; dx <= 1 && !found; ++dx) {
          const int d[3] = {dx, dy, dz};
          bool touches = true;
          for (int k = 0; k < 3; ++k)
            touches = touches && (d[k] == 0 || (d[k] < 0 ? f[k] < kFaceEps : f[k] > 1.0 - kFaceEps));
          if (!touches || (classify(dx, dy, dz) & 7) != kOccCls) continue;
          seed_cell_ += Eigen::Vector3i(dx, dy, dz);
          found = true;
        }
    if (!found) return a;
    next_stamp();
    band_z_ = origin_.z() + (seed_cell_.z() + 0.5) * res_;
  }
  std::uint32_t& c0 = classify(0, 0, 0);

  // GetObstacleFrontiers: bounded 26-connected flood fill of occupied cells.
  const int h = hr_ + 1, hz = hz_ + 1;
  auto decode = [&](std::int32_t i, int& dx, int& dy, int& dz) {
    dx = i % wx_ - h;
    dy = (i / wx_) % wx_ - h;
    dz = i / (wx_ * wx_) - hz;
  };
  queue_.clear();
  region_.clear();
  c0 |= kRegionFlag;
  queue_.push_back(window_index(0, 0, 0));
  region_.push_back(queue_.back());
  const long r2 = static_cast<long>(hr_) * hr_;
  const int sy = wx_, sz = wx_ * wx_;
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    const std::int32_t base = queue_[head];
    int x, y, z;
    decode(base, x, y, z);
    for (int dz = -1; dz <= 1; ++dz) {
      const int nz = z + dz;
      if (nz > hz_ || nz < -hz_) continue;  // outside the band: not part of the region
      for (int dy = -1; dy <= 1; ++dy) {
        const int ny = y + dy;
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const int nx = x + dx;
          const int ni = base + dz * sz + dy * sy + dx;
          const bool inside = static_cast<long>(nx) * nx + static_cast<long>(ny) * ny <= r2;
          if (!inside) {
            if (std::abs(nx) <= h && std::abs(ny) <= h && (classify_idx(ni, nx, ny, nz) & 7) == kOccCls)
              a.truncated = true;
            continue;
          }
          std::uint32_t& c = classify_idx(ni, nx, ny, nz);
          if ((c & 7) != kOccCls || (c & kRegionFlag)) continue;
          if (static_cast<int>(region_.size()) >= config_.max_region_cells) {
            a.truncated = true;
            continue;
          }
          c |= kRegionFlag;
          queue_.push_back(ni);
          region_.push_back(ni);
        }
      }
    }
  }
  a.region_cells = static_cast<int>(region_.size());

  // OFs: region cells with a free or unknown 6-neighbour. queue_ is reused
  // to hold them.
  queue_.clear();
  static constexpr int kN6[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const int d6[6] = {1, -1, sy, -sy, sz, -sz};
  px_.clear();
  py_.clear();
  for (const std::int32_t i : region_) {
    int x, y, z;
    decode(i, x, y, z);
    for (int k = 0; k < 6; ++k) {
      const std::uint32_t c = classify_idx(i + d6[k], x + kN6[k][0], y + kN6[k][1], z + kN6[k][2]) & 7;
      if (c == kFreeCls || c == kUnknownCls) {
        queue_.push_back(i);
        break;
      }
    }
  }
  a.frontier_count = static_cast<int>(queue_.size());
  const std::vector<std::int32_t>& pts = queue_.size() >= 2 ? queue_ : region_;
  for (const auto i : pts) {
    int x, y, z;
    decode(i, x, y, z);
    px_.push_back(origin_.x() + (seed_cell_.x() + x + 0.5) * res_);
    py_.push_back(origin_.y() + (seed_cell_.y() + y + 0.5) * res_);
  }
  const std::size_t np = px_.size();

  // PCA of the horizontal coordinates.
  Vec2 mean = Vec2::Zero();
  for (std::size_t k = 0; k < np; ++k) mean += Vec2(px_[k], py_[k]);
  mean /= static_cast<double>(np);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (std::size_t k = 0; k < np; ++k) {
    const Vec2 d(px_[k] - mean.x(), py_[k] - mean.y());
    cov += d * d.transpose();
  }
  Vec2 dir = Vec2::UnitX();
  if (np >= 2 && cov.trace() > 0.0) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    dir = es.eigenvectors().col(1).normalized();  // largest eigenvalue
  }
  if (dir.x() < 0.0 || (dir.x() == 0.0 && dir.y() < 0.0)) dir = -dir;
  centroid_ = mean;
  dir_ = dir;
  a.principal_direction = Vec3(dir.x(), dir.y(), 0.0);

  // GetEndPoints: extremes along d; the lateral extent near each end.
  const Vec2 perp(-dir.y(), dir.x());
  double t_max = -1e300, t_min = 1e300;
  for (std::size_t k = 0; k < np; ++k) {
    const double t = Vec2(px_[k] - mean.x(), py_[k] - mean.y()).dot(dir);
    t_max = std::max(t_max, t);
    t_min = std::min(t_min, t);
  }
  double l1_lo = 1e300, l1_hi = -1e300, l2_lo = 1e300, l2_hi = -1e300;
  for (std::size_t k = 0; k < np; ++k) {
    const Vec2 d(px_[k] - mean.x(), py_[k] - mean.y());
    const double t = d.dot(dir), l = d.dot(perp);
    if (t >= t_max - config_.end_slice) {
      l1_lo = std::min(l1_lo, l);
      l1_hi = std::max(l1_hi, l);
    }
    if (t <= t_min + config_.end_slice) {
      l2_lo = std::min(l2_lo, l);
      l2_hi = std::max(l2_hi, l);
    }
  }
  const double half = 0.5 * res_;  // cell centres -> faces
  const Vec2 e1 = mean + (t_max + half) * dir, e2 = mean + (t_min - half) * dir;
  a.endpoint1 = Vec3(e1.x(), e1.y(), seed.z());
  a.endpoint2 = Vec3(e2.x(), e2.y(), seed.z());
  a.extent = (a.endpoint1 - a.endpoint2).norm();

  // ExistFreeNeighbors at both ends.
  const EndSlab s1 = inspect_slab(map, t_max, +1.0, l1_lo, l1_hi);
  const EndSlab s2 = inspect_slab(map, t_min, -1.0, l2_lo, l2_hi);
  auto gap = [&](const EndSlab& e) {
    const int all = e.free + e.occupied + e.unknown;
    return e.free >= config_.min_free_neighbors && e.free >= config_.min_free_fraction * all;
  };
  a.free_neighbors1 = gap(s1);
  a.free_neighbors2 = gap(s2);
  if (s1.free > 0) a.free_center1 = s1.free_sum / s1.free;
  if (s2.free > 0) a.free_center2 = s2.free_sum / s2.free;
  a.end1_unknown = 2 * s1.unknown > s1.free + s1.occupied + s1.unknown;
  a.end2_unknown = 2 * s2.unknown > s2.free + s2.occupied + s2.unknown;

  const double reach =
      config_.free_neighbor_reach > 0.0 ? config_.free_neighbor_reach : 0.5 * config_.large_threshold;
  const double t_seed = Vec2(seed.x() - mean.x(), seed.y() - mean.y()).dot(dir);
  const bool near1 = t_max + half - t_seed <= reach, near2 = t_seed - (t_min - half) <= reach;
  if ((a.free_neighbors1 && near1) || (a.free_neighbors2 && near2)) {
    a.verdict = ObstacleVerdict::kFreeNeighbors;
  } else {
    a.verdict = a.extent > config_.large_threshold ? ObstacleVerdict::kLarge : ObstacleVerdict::kSmall;
  }
  return a;
}

// ------------------------------------------------------------ Alg. 1
DetectionResult LargeObstacleDetector::detect(const map::OccupancyMap& map, const spline::UniformBSpline& core,
                                              double now) {
  const auto t_start = std::chrono::steady_clock::now();
  DetectionResult r;
  auto finish = [&]() {
    r.compute_time_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
    return r;
  };
  const double res = map.resolution();
  if (core.empty() || !std::isfinite(now) || !(res > 0.0) || !std::isfinite(res)) {
    r.status = DetectionStatus::kInvalidInput;
    return finish();
  }
  const double t_end = core.end_time();
  double t = std::clamp(now, core.start_time(), t_end);
  bool have_region = false;
  Vec3 p = core.position(t);
  for (;;) {
    ++r.samples;
    if (map.raw_state(p) == map::CellState::kOccupied && !(have_region && region_contains(p))) {
      ObstacleAnalysis a = analyze(map, p);
      r.obstacle = a;
      r.collision_point = p;
      r.collision_time = t;
      if (a.verdict == ObstacleVerdict::kLarge) {
        r.status = DetectionStatus::kLargeObstacle;
        return finish();
      }
      ++r.obstacles_skipped;  // JumpObstacle: samples inside this region are skipped
      have_region = a.verdict != ObstacleVerdict::kNone;
    }
    if (t >= t_end) break;
    if (config_.horizon > 0.0 && r.checked_length >= config_.horizon) break;
    const double speed = core.velocity(t).norm();
    const double dt = std::min(core.knot_span(), config_.step / std::max(speed, 1e-9));
    const double t_next = std::min(t + dt, t_end);
    const Vec3 p_next = core.position(t_next);
    r.checked_length += (p_next - p).norm();
    t = t_next;
    p = p_next;
  }
  r.status = r.obstacles_skipped > 0 ? DetectionStatus::kPassable : DetectionStatus::kClear;
  return finish();
}

// ------------------------------------------------------------ local step
BoundaryPointResult LargeObstacleDetector::find_boundary_point(const map::OccupancyMap& map, const Vec3& endpoint,
                                                               const Vec3& direction) {
  BoundaryPointResult out;
  const double res = map.resolution();
  if (!(res > 0.0) || !endpoint.allFinite() || !direction.allFinite()) return out;
  Vec2 sd(direction.x(), direction.y());
  if (!(sd.norm() > 1e-9)) return out;
  sd.normalize();
  // Nearest occupied cell around the endpoint (cylinder, height band).
  const int hr = std::max(1, static_cast<int>(std::ceil(config_.boundary_search_radius / res - 1e-9)));
  const int hz = std::max(0, static_cast<int>(std::floor(config_.band_half_height / res + 1e-9)));
  const Vec3 origin = map.bounds().min().allFinite() ? Vec3(map.bounds().min()) : Vec3::Zero();
  const Eigen::Vector3i ec = ((endpoint - origin) / res).array().floor().cast<int>();
  double best = 1e300;
  Vec3 seed = Vec3::Zero();
  int n_free = 0, n_unknown = 0;
  Vec3 free_sum = Vec3::Zero();
  for (int dz = -hz; dz <= hz; ++dz)
    for (int dy = -hr; dy <= hr; ++dy)
      for (int dx = -hr; dx <= hr; ++dx) {
        if (dx * dx + dy * dy > hr * hr) continue;
        const Vec3 p = origin + (ec.cast<double>() + Vec3(dx + 0.5, dy + 0.5, dz + 0.5)) * res;
        const map::CellState s = map.raw_state(p);
        if (s == map::CellState::kOccupied) {
          const double d2 = (p - endpoint).squaredNorm();
          if (d2 < best) {
            best = d2;
            seed = p;
          }
        } else if (s == map::CellState::kFree) {
          ++n_free;
          free_sum += p;
        } else {
          ++n_unknown;
        }
      }
  if (best < 1e300) {
    out.obstacle_seen = true;
    out.analysis = analyze(map, seed);
    const Vec3 d = out.analysis.principal_direction;
    const bool plus = Vec2(d.x(), d.y()).dot(sd) >= 0.0;
    out.principal_direction = plus ? d : Vec3(-d);
    out.endpoint = plus ? out.analysis.endpoint1 : out.analysis.endpoint2;
    out.found = plus ? out.analysis.free_neighbors1 : out.analysis.free_neighbors2;
    if (out.found) out.boundary_point = plus ? out.analysis.free_center1 : out.analysis.free_center2;
    return out;
  }
  // The own map holds no obstacle near the endpoint: free surroundings are free neighbours.
  if (n_free >= config_.min_free_neighbors && n_free > n_unknown) {
    out.found = true;
    out.boundary_point = free_sum / n_free;
  }
  return out;
}

}  // namespace vcore::obstacle
