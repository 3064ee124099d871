#include "vcore/opt/astar.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <new>
#include <ostream>

#include "vcore/core/error.hpp"
#include "work_units.hpp"
#include "vcore/map/voxel_grid.hpp"

namespace vcore::opt {

const char* to_string(AStarStatus s) noexcept {
  switch (s) {
    case AStarStatus::kFound: return "found";
    case AStarStatus::kStartBlocked: return "start_blocked";
    case AStarStatus::kGoalBlocked: return "goal_blocked";
    case AStarStatus::kNoPath: return "no_path";
    case AStarStatus::kLimitReached: return "limit_reached";
  }
  return "?";
}
std::ostream& operator<<(std::ostream& os, AStarStatus s) { return os << to_string(s); }

void AStarConfig::validate() const {
  require(std::isfinite(resolution) && resolution > 0.0, "AStarConfig.resolution", resolution,
          "must be finite and > 0");
  require(std::isfinite(margin) && margin >= 0.0, "AStarConfig.margin", margin, "must be finite and >= 0");
  require(std::isfinite(heuristic_weight) && heuristic_weight >= 1.0, "AStarConfig.heuristic_weight",
          heuristic_weight, "must be finite and >= 1");
  require(max_expansions >= 1, "AStarConfig.max_expansions", max_expansions, "must be >= 1");
  require(std::isfinite(unknown_cost) && unknown_cost >= 1.0, "AStarConfig.unknown_cost", unknown_cost,
          "must be finite and >= 1");
  require(std::isfinite(vertical_cost) && vertical_cost >= 1.0, "AStarConfig.vertical_cost", vertical_cost,
          "must be finite and >= 1");
  require(std::isfinite(clearance) && clearance >= 0.0, "AStarConfig.clearance", clearance,
          "must be finite and >= 0");
}

namespace {
constexpr std::int64_t kMaxCells = 4'000'000;  // ~ 64 MB of buffers (16 bytes a cell) at most
constexpr float kLeaveCost = 20.0f;             // step cost factor inside the start's inflation
constexpr std::size_t kMemoMax = 256;           // searches remembered at most (a replan makes 1-100)
}

AStar::AStar(const AStarConfig& config) : config_(config) { config_.validate(); }

void AStar::resize_buffers(std::size_t cells, bool resident) {
  // Zero-filled: every stamp zero (every cell invalid); resident at once
  // or mapped as searches reach them. No capacity until the buffer is there.
  nodes_.reset(cells, resident);
  generation_ = 0;
  cache_generation_ = 0;
  frame_map_ = nullptr;  // no frame: the next search frames its box
  dims_ = Eigen::Vector3i::Zero();
}

void AStar::next_generation() noexcept {
  if (++generation_ == 0) {  // wrapped: every stamp invalid again
    for (std::size_t i = 0; i < nodes_.size(); ++i) nodes_[i].stamp = 0;
    generation_ = 1;
  }
}

void AStar::invalidate_cache() noexcept {
  if (++cache_generation_ == 0) {  // wrapped: every stamp invalid again
    for (std::size_t i = 0; i < nodes_.size(); ++i) nodes_[i].cache_stamp = 0;
    cache_generation_ = 1;
  }
}

void AStar::reserve(std::int64_t cells) noexcept {
  try {  // the memo's usual capacity too (longer paths grow it once, not every plan)
    memo_.reserve(kMemoMax);
    memo_points_.reserve(64 * kMemoMax);
  } catch (const std::bad_alloc&) {
  }
  const std::size_t total = static_cast<std::size_t>(std::clamp<std::int64_t>(cells, 0, 4'000'000));
  if (nodes_.size() >= total) {
    reserved_ = std::max<std::int64_t>(reserved_, static_cast<std::int64_t>(nodes_.size()));
    return;
  }
  try {
    resize_buffers(total, /*resident=*/true);
    reserved_ = static_cast<std::int64_t>(total);
  } catch (const std::bad_alloc&) {
    // Searches size the buffers themselves later.
  }
}


inline void AStar::touch(std::size_t idx) {
  if (nodes_[idx].stamp != generation_) {
    nodes_[idx].stamp = generation_;
    nodes_[idx].g = std::numeric_limits<float>::infinity();
    nodes_[idx].parent = kNoParent;
    nodes_[idx].closed = 0;
  }
}

inline void AStar::touch_cache(std::size_t idx) {
  if (nodes_[idx].cache_stamp != cache_generation_) {
    nodes_[idx].cache_stamp = cache_generation_;
    nodes_[idx].state = 0;
    nodes_[idx].base = 0;
  }
}

unsigned char AStar::base_state(const map::OccupancyMap& map, int x, int y, int z) {
  const std::size_t idx = static_cast<std::size_t>(x + dims_.x() * (y + dims_.y() * z));
  touch_cache(idx);
  if (nodes_[idx].base == 0) {
    map::CellState s, raw;
    if (grid_) {
      // The map's own cell: read by index (no coordinates, no virtual call).
      const int mx = frame_lo_.x() + x, my = frame_lo_.y() + y, mz = frame_lo_.z() + z;
      const Eigen::Vector3i gd = grid_->dims();
      if (mx >= gd.x() || my >= gd.y() || mz >= gd.z()) {
        s = raw = map::CellState::kUnknown;
      } else {
        s = grid_->cell_state(mx, my, mz);
        raw = s == map::CellState::kOccupied ? grid_->raw_cell_state(mx, my, mz) : s;
      }
    } else {
      const Vec3 c = centre(x, y, z);
      s = map.state(c);
      raw = s == map::CellState::kOccupied ? map.raw_state(c) : s;
    }
    nodes_[idx].base = s == map::CellState::kFree ? 1 : s == map::CellState::kUnknown ? 2 : raw == map::CellState::kOccupied ? 4 : 3;
  }
  return nodes_[idx].base;
}

FreeHints::FreeHints(double cell, std::size_t capacity) : cell_(cell), capacity_(capacity) {
  require(std::isfinite(cell) && cell > 0.0, "FreeHints.cell", cell, "must be finite and > 0");
  require(capacity >= 1, "FreeHints.capacity", static_cast<double>(capacity), "must be >= 1");
  last_of_.fill(kNoKey);
}

bool FreeHints::key(const Vec3& p, std::uint64_t& k) const {
  if (!p.allFinite()) return false;
  // 21 bits an axis, offset so that +-2^20 cells fit (+-210 km at 0.2 m).
  constexpr std::int64_t kOff = std::int64_t{1} << 20, kMask = (std::int64_t{1} << 21) - 1;
  std::uint64_t out = 0;
  for (int a = 0; a < 3; ++a) {
    const double c = std::floor(p[a] / cell_);
    if (std::abs(c) >= static_cast<double>(kOff)) return false;
    out = (out << 21) | static_cast<std::uint64_t>((static_cast<std::int64_t>(c) + kOff) & kMask);
  }
  k = out;
  return true;
}

std::size_t FreeHints::probe(std::uint64_t k) const noexcept {
  // A 64-bit finalizer (MurmurHash3's fmix64): the keys are packed cell
  // coordinates, whose low bits alone would crowd neighbouring cells.
  std::uint64_t h = k;
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  const std::size_t mask = table_.size() - 1;
  std::size_t i = static_cast<std::size_t>(h) & mask;
  while (table_[i].key != kNoKey && table_[i].key != k) i = (i + 1) & mask;
  return i;
}

void FreeHints::grow() {
  std::vector<Slot> old;
  old.swap(table_);
  table_.assign(old.empty() ? 1024 : 2 * old.size(), Slot{kNoKey, 0});
  for (const Slot& e : old)
    if (e.key != kNoKey) table_[probe(e.key)] = e;
}

bool FreeHints::add(const Vec3& p, int source) {
  std::uint64_t k;
  if (!key(p, k)) return true;
  std::uint64_t& last = last_of_[static_cast<std::size_t>(slot(source))];
  if (k == last) return true;  // this source's bit is set there already
  if (table_.empty()) grow();
  std::size_t i = probe(k);
  if (table_[i].key == kNoKey) {
    if (count_ >= capacity_) return false;
    if (2 * (count_ + 1) > table_.size()) {
      grow();
      i = probe(k);
    }
    table_[i] = Slot{k, 0};
    ++count_;
  }
  table_[i].sources |= bit(source);
  last = k;
  return true;
}

bool FreeHints::contains(const Vec3& p) const {
  std::uint64_t k;
  if (count_ == 0 || !key(p, k)) return false;
  const Slot& e = table_[probe(k)];
  return e.key == k && (e.sources & active_) != 0;
}

inline bool AStar::blocked(const map::OccupancyMap& map, int x, int y, int z) {
  return blocked(map, x, y, z, static_cast<std::size_t>(x + dims_.x() * (y + dims_.y() * z)));
}

inline bool AStar::blocked(const map::OccupancyMap& map, int x, int y, int z, std::size_t idx) {
  if (nodes_[idx].cache_stamp == cache_generation_ && nodes_[idx].state != 0 &&
      (nodes_[idx].state != 4 || leave_cells_ == 0))
    return nodes_[idx].state == 2 || nodes_[idx].state == 4;  // known (the common case)
  return blocked_slow(map, x, y, z, idx);
}

bool AStar::blocked_slow(const map::OccupancyMap& map, int x, int y, int z, std::size_t idx) {
  touch_cache(idx);
  if (nodes_[idx].state == 0) {
    // A cell's first reading in this search (the map, the clearance, the
    // avoided regions): what a search's time goes into besides its heap.
    if (budget_) budget_->charge(kCellReadUnits);
    const Vec3 c = centre(x, y, z);
    const unsigned char b0 = base_state(map, x, y, z);
    bool b = b0 >= 3 || (b0 == 2 && !config_.unknown_is_free);
    // Blocked by the inflation or the clearance only (no sensed obstacle in
    // the cell itself): a start there may leave through such cells.
    bool soft = b0 == 3;
    // A cell something has shown free (FreeHints: a neighbour flew there)
    // needs no clearance (the gap it lies in has been flown) and costs as
    // seen free space; looked up only where that matters (a hash lookup).
    int hinted = -1;  // -1: not looked up
    auto is_hinted = [&] {
      if (hinted < 0) {
        if (hints_ && budget_) budget_->charge(kHintLookupUnits);
        hinted = hints_ && hints_->contains(c) ? 1 : 0;
      }
      return hinted == 1;
    };
    if (!b && config_.clearance > 0.0) {
      if (budget_) budget_->charge(kClearanceReadUnits);
      // Keep the clearance: occupied space this far away blocks the cell too
      // (unknown space there does not: the centre decides that).
      if (clear_cells_) {
        // The search lattice is the map's: the 10 points lie in fixed
        // neighbour cells, whose (cached) states answer.
        for (const Eigen::Vector3i& o : clear_offsets_) {
          const int ox = x + o.x(), oy = y + o.y(), oz = z + o.z();
          const bool inside = ox >= 0 && oy >= 0 && oz >= 0 && ox < dims_.x() && oy < dims_.y() && oz < dims_.z();
          const bool occ = inside ? base_state(map, ox, oy, oz) >= 3
                                  : map.state(centre(ox, oy, oz)) == map::CellState::kOccupied;
          if (occ) {
            b = soft = !is_hinted();
            break;
          }
        }
      } else {
        const double r = config_.clearance, d = r * std::sqrt(0.5);
        const Vec3 offsets[10] = {{r, 0, 0},  {-r, 0, 0}, {0, r, 0},  {0, -r, 0}, {d, d, 0},
                                  {d, -d, 0}, {-d, d, 0}, {-d, -d, 0}, {0, 0, r}, {0, 0, -r}};
        for (const Vec3& o : offsets)
          if (map.state(c + o) == map::CellState::kOccupied) {
            b = soft = !is_hinted();
            break;
          }
      }
    }
    if (!b && (c.z() < z_lo_ || c.z() > z_hi_)) {
      b = true;
      soft = false;
    }
    if (!b && avoid_)
      for (const Avoid& a : *avoid_)
        if ((c - a.center).head<2>().squaredNorm() <= a.radius * a.radius &&
            std::abs(c.z() - a.center.z()) <= a.half_height) {
          b = true;
          soft = false;
          break;
        }
    nodes_[idx].state = !b ? (b0 == 2 && !is_hinted() ? 3 : 1) : (soft ? 4 : 2);
  }
  if (nodes_[idx].state == 4 && leave_cells_ > 0) {
    // Near a start inside the inflation: the way out.
    const int dx = x - leave_from_.x(), dy = y - leave_from_.y(), dz = z - leave_from_.z();
    if (dx * dx + dy * dy + dz * dz <= leave_cells_ * leave_cells_) return false;
  }
  return nodes_[idx].state == 2 || nodes_[idx].state == 4;
}

namespace {
/// Lattice cell of p: cells of edge res from the map's minimum corner (p
/// clamped to the map grown by `pad`, so that the index cannot overflow).
Eigen::Vector3i lattice_cell(const Vec3& p, const Box3& map, double res, double pad) {
  const Vec3 q = p.cwiseMax(map.min() - Vec3::Constant(pad)).cwiseMin(map.max() + Vec3::Constant(pad));
  return ((q - map.min()) / res).array().floor().cast<int>();
}
}  // namespace

void AStar::frame(const map::OccupancyMap& map, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                  const Eigen::Vector3i& map_cells) {
  const Box3 mb = map.bounds();
  const bool same_map = frame_map_ == &map && frame_bounds_.min() == mb.min() && frame_bounds_.max() == mb.max();
  if (same_map && (lo.array() >= frame_lo_.array()).all() && (hi.array() <= (frame_lo_ + dims_).array()).all())
    return;
  const Eigen::Vector3i need = hi - lo;
  const std::size_t total = static_cast<std::size_t>(need.x()) * need.y() * need.z();
  const std::size_t have = nodes_.size();
  if (have < total) {
    // Grow by half again: a flight's boxes vary, few re-allocations.
    resize_buffers(std::min<std::size_t>(static_cast<std::size_t>(kMaxCells), std::max(total, have + have / 2)));
  }
  // As much room round the box as the buffer holds (up to 32 cells a side),
  // so that the next boxes nearby fit too.
  auto dims_with = [&](int g) -> Eigen::Vector3i { return (need + Eigen::Vector3i::Constant(2 * g)).cwiseMin(map_cells); };
  auto cells_of = [](const Eigen::Vector3i& d) {
    return static_cast<std::size_t>(d.x()) * static_cast<std::size_t>(d.y()) * static_cast<std::size_t>(d.z());
  };
  int g = 0;
  while (g < 32 && cells_of(dims_with(g + 1)) <= nodes_.size()) ++g;
  dims_ = dims_with(g);
  for (int a = 0; a < 3; ++a)
    frame_lo_[a] = std::clamp(lo[a] - g, std::max(0, hi[a] - dims_[a]), std::min(lo[a], map_cells[a] - dims_[a]));
  frame_map_ = &map;
  frame_bounds_ = mb;
  // Indexing changed: invalidate everything.
  next_generation();
  invalidate_cache();
}

AStarStatus AStar::search(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, Vec3List& path) {
  path.clear();
  expansions_ = 0;
  if (!start.allFinite() || !goal.allFinite()) return AStarStatus::kNoPath;
  if (!memo_on_) return search_box(map, start, goal, path);
  const Box3 mb = map.bounds();
  const double res = config_.resolution, pad = config_.margin + 2.0 * res;
  const Eigen::Vector3i sc = lattice_cell(start, mb, res, pad), gc = lattice_cell(goal, mb, res, pad);
  for (const MemoEntry& e : memo_)
    if (e.start == sc && e.goal == gc) {
      ++memo_hits_;
      if (e.status != AStarStatus::kFound) return e.status;
      path.assign(memo_points_.begin() + static_cast<std::ptrdiff_t>(e.first),
                  memo_points_.begin() + static_cast<std::ptrdiff_t>(e.first + e.count));
      path.front() = start;
      if (path.size() == 1) path.push_back(goal);
      else path.back() = goal;
      return AStarStatus::kFound;
    }
  const AStarStatus st = search_box(map, start, goal, path);
  // Not remembered: a search stopped by the budget (its answer depends on
  // it), and any beyond kMemoMax (the look-up is linear).
  if (st == AStarStatus::kLimitReached || memo_.size() >= kMemoMax) return st;
  try {
    MemoEntry e{sc, gc, st, memo_points_.size(), 0};
    if (st == AStarStatus::kFound) {
      // The cell centres (the ends are this start and goal; a repeat puts
      // its own there, so only their count matters).
      memo_points_.insert(memo_points_.end(), path.begin(), path.end());
      e.count = path.size();
    }
    memo_.push_back(e);
  } catch (const std::bad_alloc&) {
    clear_memo();
  }
  return st;
}

AStarStatus AStar::search_box(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, Vec3List& path) {
  path.clear();
  expansions_ = 0;
  if (budget_) {
    // A search begun once the budget is spent stops at once (a plan's
    // front end runs one per colliding run, each maybe shorter than a
    // polling period).
    budget_->charge(kSearchUnits);
    if (budget_->expired()) return AStarStatus::kLimitReached;
  }
  const double res = config_.resolution;
  // Search box: whole lattice cells (edge res, from the map's minimum
  // corner) within the margin of the start's and the goal's cells, inside
  // the map: the search depends on the cells of start and goal only.
  const Box3 mb = map.bounds();
  const Vec3 corner = mb.min();
  if (mb.isEmpty()) return AStarStatus::kStartBlocked;
  const Eigen::Vector3i map_cells = (mb.sizes() / res).array().ceil().cast<int>().max(1);
  const double pad = config_.margin + 2.0 * res;
  const Eigen::Vector3i sc0 = lattice_cell(start, mb, res, pad), gc0 = lattice_cell(goal, mb, res, pad);
  auto box_cells = [&](double margin, Eigen::Vector3i& lo, Eigen::Vector3i& hi) {
    const int m = static_cast<int>(std::ceil(margin / res - 1e-9));
    lo = (sc0.cwiseMin(gc0) - Eigen::Vector3i::Constant(m)).cwiseMax(0);
    hi = (sc0.cwiseMax(gc0) + Eigen::Vector3i::Constant(m + 1)).cwiseMin(map_cells);
    return (hi.array() > lo.array()).all();
  };
  Eigen::Vector3i lo, hi;
  if (!box_cells(config_.margin, lo, hi)) return AStarStatus::kStartBlocked;
  Eigen::Vector3i dims = hi - lo;
  // After reserve() the buffers never grow inside a search: a larger box
  // first loses margin, then the search gives up.
  const std::int64_t cap = reserved_ > 0 ? reserved_ : kMaxCells;
  if (static_cast<std::int64_t>(dims.x()) * dims.y() * dims.z() > cap) {
    // Too big: keep it around the segment, thinner margin.
    const double m2 = std::max(res * 4, config_.margin * 0.5);
    if (!box_cells(m2, lo, hi)) return AStarStatus::kStartBlocked;
    dims = hi - lo;
    if (static_cast<std::int64_t>(dims.x()) * dims.y() * dims.z() > cap) return AStarStatus::kLimitReached;
  }
  // A VoxelGrid of the search's resolution has the search's lattice (both
  // from the bounds' minimum corner): its cells are read by index.
  grid_ = dynamic_cast<const map::VoxelGrid*>(&map);
  if (grid_ && std::abs(grid_->resolution() - res) > 1e-9 * res) grid_ = nullptr;
  // The clearance points of a cell centre lie in fixed neighbour cells when
  // the map's cells are the search's (same edge, same corner).
  clear_cells_ = config_.clearance > 0.0 && std::abs(map.resolution() - res) <= 1e-9 * res;
  if (clear_cells_) {
    const double r = config_.clearance, d = r * std::sqrt(0.5);
    const Vec3 offsets[10] = {{r, 0, 0},  {-r, 0, 0}, {0, r, 0},  {0, -r, 0}, {d, d, 0},
                              {d, -d, 0}, {-d, d, 0}, {-d, -d, 0}, {0, 0, r}, {0, 0, -r}};
    for (int k = 0; k < 10; ++k)
      clear_offsets_[k] = (offsets[k] / res + Vec3::Constant(0.5)).array().floor().cast<int>();
  }
  frame(map, lo, hi, map_cells);
  next_generation();
  // Cached map states outlive a search only while the memo's promise holds
  // (the caller clears it whenever the map may have changed).
  if (!memo_on_) invalidate_cache();
  box_origin_ = corner + lo.cast<double>() * res;
  box_offset_ = lo - frame_lo_;
  const Eigen::Vector3i blo = box_offset_, bhi = box_offset_ + dims;  // the box in frame cells

  // The start's and the goal's cells in the box (the lattice cells, not
  // recomputed from the box's corner: no rounding between the two).
  auto in_box = [&](const Eigen::Vector3i& c) -> Eigen::Vector3i {
    return (c - lo).cwiseMax(0).cwiseMin(dims - Eigen::Vector3i::Ones()) + blo;
  };
  auto index = [&](const Eigen::Vector3i& c) { return c.x() + dims_.x() * (c.y() + dims_.y() * c.z()); };
  // Two cells round; with a clearance (or for a start leaving the
  // inflation) far enough to leave the clearance and the map's inflation
  // (a drone wedged between two trunks has no free cell nearer).
  const int reach_wide = 2 + static_cast<int>(std::ceil((config_.clearance + map.inflation()) / res));
  const int reach_default = config_.clearance > 0.0 ? reach_wide : 2;
  auto free_near = [&](Eigen::Vector3i c, Eigen::Vector3i& out, int reach) {
    if (!blocked(map, c.x(), c.y(), c.z())) {
      out = c;
      return true;
    }
    double best = std::numeric_limits<double>::infinity();
    bool found = false;
    for (int r = 1; r <= reach && !found; ++r)
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const Eigen::Vector3i n = c + Eigen::Vector3i(dx, dy, dz);
            if ((n.array() < blo.array()).any() || (n.array() >= bhi.array()).any()) continue;
            if (blocked(map, n.x(), n.y(), n.z())) continue;
            const double d = Eigen::Vector3d(dx, dy, dz).squaredNorm();
            if (d < best) {
              best = d;
              out = n;
              found = true;
            }
          }
    return found;
  };
  Eigen::Vector3i sc, gc;
  leave_cells_ = 0;
  if (!free_near(in_box(gc0), gc, reach_default)) return AStarStatus::kGoalBlocked;
  sc = in_box(sc0);
  blocked(map, sc.x(), sc.y(), sc.z());
  if (nodes_[static_cast<std::size_t>(index(sc))].state == 4) {
    // A start inside the inflation (or the clearance), not in a sensed
    // obstacle: the search leaves through the inflated cells within one
    // cell more than its nearest free cell, each step there at kLeaveCost,
    // so the path takes the shortest way out (not a jump to the nearest
    // free cell across a gap the inflated map has closed), and a gap
    // closed farther off stays closed (no tunnel toward the goal).
    Eigen::Vector3i nearest;
    if (!free_near(sc, nearest, reach_wide)) return AStarStatus::kStartBlocked;
    leave_from_ = sc;
    leave_cells_ = (nearest - sc).cwiseAbs().maxCoeff() + 1;
  } else if (!free_near(sc, sc, reach_default)) {
    return AStarStatus::kStartBlocked;
  } else if (edge_leave_ > 0.0) {
    // A free start on the inflation's edge (set_edge_leave): inflated cells
    // within the radius are passable (at kLeaveCost a step).
    leave_from_ = sc;
    leave_cells_ = std::max(1, static_cast<int>(std::ceil(edge_leave_ / res - 1e-9)));
  }
  const int s_idx = index(sc), g_idx = index(gc);
  // The open list orders equal keys by the cell's index in the box (not in
  // the frame): a search's answer depends on its box alone.
  const int bnx = dims.x(), bnxy = dims.x() * dims.y();
  auto box_index = [&](int x, int y, int z) { return (x - blo.x()) + bnx * ((y - blo.y()) + dims.y() * (z - blo.z())); };

  // Scaled by the unknown cost: the way ahead is mostly unseen, and an
  // unscaled heuristic would search every known cell first.
  const double hw = config_.heuristic_weight * config_.unknown_cost * 1.0001;
  auto h = [&](const Eigen::Vector3i& c) {
    return static_cast<float>(hw * res * (c - gc).cast<double>().norm());
  };
  // Step length by (horizontal cells moved squared, vertical cells moved),
  // the vertical part weighted; a step into unknown space costs more.
  float step_len[3][2];
  for (int h2 = 0; h2 < 3; ++h2)
    for (int v = 0; v < 2; ++v)
      step_len[h2][v] = static_cast<float>(res) *
                        static_cast<float>(std::sqrt(h2 + v * config_.vertical_cost * config_.vertical_cost));
  const float unknown_factor = static_cast<float>(config_.unknown_cost);
  heap_.clear();
  touch(static_cast<std::size_t>(s_idx));
  nodes_[static_cast<std::size_t>(s_idx)].g = 0.0f;
  heap_.emplace_back(h(sc), box_index(sc.x(), sc.y(), sc.z()));
  const auto cmp = std::greater<std::pair<float, int>>();
  const int nx = dims_.x(), nxy = dims_.x() * dims_.y();
  bool found = false;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), cmp);
    const int bcur = heap_.back().second;
    heap_.pop_back();
    const int bz = bcur / bnxy, by = (bcur - bz * bnxy) / bnx, bx = bcur - bz * bnxy - by * bnx;
    const int cx = bx + blo.x(), cy = by + blo.y(), cz = bz + blo.z();
    const int cur = cx + nx * cy + nxy * cz;
    const std::size_t ucur = static_cast<std::size_t>(cur);
    if (nodes_[ucur].closed) continue;
    nodes_[ucur].closed = 1;
    if (cur == g_idx) {
      found = true;
      break;
    }
    if (++expansions_ > config_.max_expansions) return AStarStatus::kLimitReached;
    // Poll the budget every 16 expansions (~5-10 us; up to 16 x 26 first
    // readings of cells, with a clearance 80 us of work).
    if ((expansions_ & 15) == 0 && budget_) {
      budget_->charge(16 * kExpansionUnits);
      if (budget_->expired()) return AStarStatus::kLimitReached;
    }
    const float gcur = nodes_[ucur].g;
    unsigned char dir = 0;  // the step's number in this loop's order (the parent's code)
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < blo.z() || z >= bhi.z()) {
        dir += 9;
        continue;
      }
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < blo.y() || y >= bhi.y()) {
          dir += 3;
          continue;
        }
        const int row = cur + nx * dy + nxy * dz, brow = bcur + bnx * dy + bnxy * dz;
        for (int dx = -1; dx <= 1; ++dx, ++dir) {
          const int x = cx + dx;
          if (x < blo.x() || x >= bhi.x() || (dx == 0 && dy == 0 && dz == 0)) continue;
          const std::size_t un = static_cast<std::size_t>(row + dx);
          touch(un);
          if (nodes_[un].closed || blocked(map, x, y, z, un)) continue;
          float step = step_len[dx * dx + dy * dy][dz != 0];
          if (nodes_[un].state == 3) step *= unknown_factor;
          else if (nodes_[un].state == 4) step *= kLeaveCost;
          const float ng = gcur + step;
          if (ng < nodes_[un].g) {
            nodes_[un].g = ng;
            nodes_[un].parent = dir;
            heap_.emplace_back(ng + h(Eigen::Vector3i(x, y, z)), brow + dx);
            std::push_heap(heap_.begin(), heap_.end(), cmp);
          }
        }
      }
    }
  }
  if (!found) return AStarStatus::kNoPath;
  Eigen::Vector3i c = gc;
  for (;;) {
    path.push_back(centre(c.x(), c.y(), c.z()));
    const unsigned char d = nodes_[static_cast<std::size_t>(index(c))].parent;
    if (index(c) == s_idx || d == kNoParent) break;
    c -= Eigen::Vector3i(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1);  // back along the step
  }
  std::reverse(path.begin(), path.end());
  path.front() = start;
  if (path.size() == 1) path.push_back(goal);
  else path.back() = goal;
  return AStarStatus::kFound;
}

}  // namespace vcore::opt
