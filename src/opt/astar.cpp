#include "vcore/opt/astar.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <new>
#include <ostream>

#include "vcore/core/error.hpp"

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

AStar::AStar(const AStarConfig& config) : config_(config) { config_.validate(); }

void AStar::resize_buffers(std::size_t cells) {
  // Default-initialised (not written) except the stamps, calloc'd to zero:
  // every cell invalid. No capacity until every buffer is there.
  cells_ = 0;
  stamp_.reset(static_cast<unsigned*>(std::calloc(cells, sizeof(unsigned))));
  if (!stamp_ && cells > 0) throw std::bad_alloc();
  g_.reset(new float[cells]);
  parent_.reset(new int[cells]);
  state_.reset(new unsigned char[cells]);
  closed_.reset(new unsigned char[cells]);
  cells_ = cells;
}

void AStar::reserve(std::int64_t cells) noexcept {
  const std::size_t total = static_cast<std::size_t>(std::clamp<std::int64_t>(cells, 0, 4'000'000));
  if (cells_ >= total) {
    reserved_ = std::max<std::int64_t>(reserved_, static_cast<std::int64_t>(cells_));
    return;
  }
  try {
    resize_buffers(total);
    generation_ = 1;
    dims_ = Eigen::Vector3i::Zero();
    reserved_ = static_cast<std::int64_t>(total);
  } catch (const std::bad_alloc&) {
    // Searches size the buffers themselves later.
  }
}



namespace {
constexpr std::int64_t kMaxCells = 4'000'000;  // ~ 60 MB of buffers at most
constexpr float kLeaveCost = 20.0f;             // step cost factor inside the start's inflation
}

bool AStar::blocked(const map::OccupancyMap& map, int x, int y, int z) {
  const std::size_t idx = static_cast<std::size_t>(x + dims_.x() * (y + dims_.y() * z));
  if (stamp_[idx] != generation_) {
    stamp_[idx] = generation_;
    g_[idx] = std::numeric_limits<float>::infinity();
    parent_[idx] = -1;
    closed_[idx] = 0;
    state_[idx] = 0;
  }
  if (state_[idx] == 0) {
    const Vec3 c = origin_ + (Eigen::Vector3d(x, y, z) + Vec3::Constant(0.5)) * config_.resolution;
    const map::CellState s = map.state(c);
    bool b = s == map::CellState::kOccupied || (s == map::CellState::kUnknown && !config_.unknown_is_free);
    // Blocked by the inflation or the clearance only (no sensed obstacle in
    // the cell itself): a start there may leave through such cells.
    bool soft = s == map::CellState::kOccupied && map.raw_state(c) != map::CellState::kOccupied;
    if (!b && config_.clearance > 0.0) {
      // Keep the clearance: occupied space this far away blocks the cell too
      // (unknown space there does not: the centre decides that).
      const double r = config_.clearance, d = r * std::sqrt(0.5);
      const Vec3 offsets[10] = {{r, 0, 0},  {-r, 0, 0}, {0, r, 0},  {0, -r, 0}, {d, d, 0},
                                {d, -d, 0}, {-d, d, 0}, {-d, -d, 0}, {0, 0, r}, {0, 0, -r}};
      for (const Vec3& o : offsets)
        if (map.state(c + o) == map::CellState::kOccupied) {
          b = soft = true;
          break;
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
    state_[idx] = !b ? (s == map::CellState::kUnknown ? 3 : 1) : (soft ? 4 : 2);
  }
  if (state_[idx] == 4 && leave_cells_ > 0) {
    // Near a start inside the inflation: the way out.
    const int dx = x - leave_from_.x(), dy = y - leave_from_.y(), dz = z - leave_from_.z();
    if (dx * dx + dy * dy + dz * dz <= leave_cells_ * leave_cells_) return false;
  }
  return state_[idx] == 2 || state_[idx] == 4;
}

AStarStatus AStar::search(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, Vec3List& path) {
  path.clear();
  expansions_ = 0;
  if (!start.allFinite() || !goal.allFinite()) return AStarStatus::kNoPath;
  const double res = config_.resolution;
  // Search box: around start and goal, inside the map.
  Box3 box(start.cwiseMin(goal) - Vec3::Constant(config_.margin), start.cwiseMax(goal) + Vec3::Constant(config_.margin));
  const Box3 mb = map.bounds();
  box = box.intersection(mb);
  if (box.isEmpty()) return AStarStatus::kStartBlocked;
  Eigen::Vector3i dims = ((box.max() - box.min()) / res).array().ceil().cast<int>().max(1);
  // After reserve() the buffers never grow inside a search: a larger box
  // first loses margin, then the search gives up.
  const std::int64_t cap = reserved_ > 0 ? reserved_ : kMaxCells;
  if (static_cast<std::int64_t>(dims.x()) * dims.y() * dims.z() > cap) {
    // Too big: keep it around the segment, thinner margin.
    const double m2 = std::max(res * 4, config_.margin * 0.5);
    box = Box3(start.cwiseMin(goal) - Vec3::Constant(m2), start.cwiseMax(goal) + Vec3::Constant(m2)).intersection(mb);
    dims = ((box.max() - box.min()) / res).array().ceil().cast<int>().max(1);
    if (static_cast<std::int64_t>(dims.x()) * dims.y() * dims.z() > cap) return AStarStatus::kLimitReached;
  }
  origin_ = box.min();
  const std::size_t total = static_cast<std::size_t>(dims.x()) * dims.y() * dims.z();
  if (dims != dims_ || cells_ < total) {
    if (cells_ < total) {
      // Grow by half again: a flight's boxes vary, few re-allocations.
      const std::size_t grown = std::min<std::size_t>(static_cast<std::size_t>(kMaxCells),
                                                      std::max(total, cells_ + cells_ / 2));
      resize_buffers(grown);
      generation_ = 0;
    }
    dims_ = dims;
    // Indexing changed: invalidate everything.
    ++generation_;
  }
  ++generation_;
  if (generation_ == 0) {  // wrapped
    std::fill(stamp_.get(), stamp_.get() + cells_, 0u);
    generation_ = 1;
  }

  auto cell_of = [&](const Vec3& p) -> Eigen::Vector3i {
    Eigen::Vector3i c = ((p - origin_) / res).array().floor().cast<int>();
    return c.cwiseMax(0).cwiseMin(dims_ - Eigen::Vector3i::Ones());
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
            if ((n.array() < 0).any() || (n.array() >= dims_.array()).any()) continue;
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
  if (!free_near(cell_of(goal), gc, reach_default)) return AStarStatus::kGoalBlocked;
  sc = cell_of(start);
  blocked(map, sc.x(), sc.y(), sc.z());
  if (state_[static_cast<std::size_t>(index(sc))] == 4) {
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
  }
  const int s_idx = index(sc), g_idx = index(gc);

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
  g_[static_cast<std::size_t>(s_idx)] = 0.0f;
  heap_.emplace_back(h(sc), s_idx);
  const auto cmp = std::greater<std::pair<float, int>>();
  const int nx = dims_.x(), nxy = dims_.x() * dims_.y();
  bool found = false;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), cmp);
    const int cur = heap_.back().second;
    heap_.pop_back();
    const std::size_t ucur = static_cast<std::size_t>(cur);
    if (closed_[ucur]) continue;
    closed_[ucur] = 1;
    if (cur == g_idx) {
      found = true;
      break;
    }
    if (++expansions_ > config_.max_expansions) return AStarStatus::kLimitReached;
    // Poll the budget every 32 expansions (~15 us).
    if ((expansions_ & 31) == 0 && budget_ && budget_->expired()) return AStarStatus::kLimitReached;
    const int cz = cur / nxy, cy = (cur - cz * nxy) / nx, cx = cur - cz * nxy - cy * nx;
    const float gcur = g_[ucur];
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= dims_.z()) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= dims_.y()) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx;
          if (x < 0 || x >= nx || (dx == 0 && dy == 0 && dz == 0)) continue;
          if (blocked(map, x, y, z)) continue;
          const int ni = x + nx * (y + dims_.y() * z);
          const std::size_t un = static_cast<std::size_t>(ni);
          if (closed_[un]) continue;
          float step = step_len[dx * dx + dy * dy][dz != 0];
          if (state_[un] == 3) step *= unknown_factor;
          else if (state_[un] == 4) step *= kLeaveCost;
          const float ng = gcur + step;
          if (ng < g_[un]) {
            g_[un] = ng;
            parent_[un] = cur;
            heap_.emplace_back(ng + h(Eigen::Vector3i(x, y, z)), ni);
            std::push_heap(heap_.begin(), heap_.end(), cmp);
          }
        }
      }
    }
  }
  if (!found) return AStarStatus::kNoPath;
  for (int c = g_idx; c != -1; c = parent_[static_cast<std::size_t>(c)]) {
    const int cz = c / nxy, cy = (c - cz * nxy) / nx, cx = c - cz * nxy - cy * nx;
    path.push_back(origin_ + (Eigen::Vector3d(cx, cy, cz) + Vec3::Constant(0.5)) * res);
    if (c == s_idx) break;
  }
  std::reverse(path.begin(), path.end());
  path.front() = start;
  if (path.size() == 1) path.push_back(goal);
  else path.back() = goal;
  return AStarStatus::kFound;
}

}  // namespace vcore::opt
