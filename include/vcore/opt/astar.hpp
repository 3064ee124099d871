#pragma once
/// @file astar.hpp
/// Grid A* on an OccupancyMap: the front end that gives the obstacle term's
/// {p, v} anchors a path around a colliding run of control points
/// (EGO-Planner / EGO-Swarm). Searches a bounded box around start and goal
/// at a fixed resolution, on a lattice fixed to the map's bounds (so a
/// search depends on the cells of its start and goal, not on where in them
/// they lie); reuses its buffers and, on request, its results.
#include <array>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <iosfwd>
#include <limits>
#include <vector>

#include "vcore/core/cpu_budget.hpp"
#include "vcore/core/zeroed_memory.hpp"
#include "vcore/core/types.hpp"
#include "vcore/map/occupancy_map.hpp"

namespace vcore::map {
class VoxelGrid;
}

namespace vcore::opt {

struct AStarConfig {
  double resolution = 0.1;     ///< search cell edge [m], > 0 (0.1 = EGO-Swarm's map)
  double margin = 3.0;         ///< box around start and goal searched [m], >= 0
  int max_expansions = 40000;  ///< node expansions before giving up, >= 1
  bool unknown_is_free = true; ///< treat unknown cells as free (EGO-Swarm: yes)
  /// Weight on the Euclidean heuristic, >= 1 (1: optimal paths; larger:
  /// greedier, far fewer expansions; the anchors only need the topology).
  double heuristic_weight = 1.5;
  /// Cost factor of a step into an unknown cell (with unknown_is_free), >= 1:
  /// above 1 the search prefers space the map has seen free, and goes
  /// through unknown space only where that saves this much length.
  double unknown_cost = 1.0;
  /// Cost factor of the vertical part of a step, >= 1: above 1 the search
  /// prefers going round to going over or under.
  double vertical_cost = 1.0;
  /// Extra distance a searched cell keeps from occupied space beyond the
  /// map's own inflation [m], >= 0: a cell counts as blocked when the map
  /// is occupied at its centre or at any of 8 horizontal and 2 vertical
  /// points this far from it. 0: the centre alone (EGO-Swarm). Above 0
  /// the search leaves out gaps the inflated map only just keeps open,
  /// which a smooth trajectory with its own soft clearance cannot fly.
  double clearance = 0.0;
  void validate() const;
};

/// Places in space that something other than the map has shown free: where a
/// neighbour flew (its body was there, so nothing solid is), kept as cells
/// of edge `cell` [m]. A search given them (AStar::set_free_hints) takes an
/// unknown cell whose centre lies in one at the cost of seen free space
/// (AStarConfig::unknown_cost does not apply): a way a neighbour has shown
/// is preferred to one nobody has seen, and a hinted cell needs no
/// AStarConfig::clearance (the gap it lies in has been flown). Occupied and
/// inflated cells stay blocked: the hints change which way a search takes
/// and how narrow a gap it accepts, never that it keeps out of the map's
/// inflation.
class FreeHints {
 public:
  /// `cell` > 0 [m], `capacity` >= 1 cells at most (add() is refused beyond).
  explicit FreeHints(double cell = 0.2, std::size_t capacity = 50000);
  /// Mark the cell holding `p` as shown free by `source` (a drone id, >= 0;
  /// sources from 63 on share one bit). Non-finite points are ignored.
  /// False when the capacity is reached (nothing added).
  bool add(const Vec3& p, int source = 0);
  /// The cell holding `p` was shown free by an active source.
  bool contains(const Vec3& p) const;
  /// Which sources count (bit i: source i; bit 63: sources 63 and up); all
  /// by default. A source whose word is no longer trusted (a neighbour gone
  /// quiet) is left out without forgetting its cells.
  void set_active(std::uint64_t mask) noexcept { active_ = mask; }
  std::uint64_t active() const noexcept { return active_; }
  static std::uint64_t bit(int source) noexcept { return std::uint64_t{1} << slot(source); }
  void clear() noexcept {
    for (Slot& e : table_) e.key = kNoKey;
    count_ = 0;
    last_of_.fill(kNoKey);
  }
  std::size_t size() const noexcept { return count_; }
  double cell() const noexcept { return cell_; }

 private:
  bool key(const Vec3& p, std::uint64_t& k) const;
  /// The bit of a source: its id, 63 for ids from 63 on (and 0 below 0).
  static int slot(int source) noexcept { return source < 63 ? (source > 0 ? source : 0) : 63; }
  double cell_;
  std::size_t capacity_;
  std::uint64_t active_ = ~std::uint64_t{0};
  static constexpr std::uint64_t kNoKey = ~std::uint64_t{0};  ///< no cell (keys use 63 bits)
  /// The cell each source's bit was last set in (a trail's points come a
  /// fraction of a cell apart: most repeat the one before; no look-up then).
  std::array<std::uint64_t, 64> last_of_;  ///< kNoKey: none yet (the constructor fills it)
  /// Cell -> sources: open addressing with linear probing in a table of a
  /// power-of-two size at most half full (kNoKey: an empty slot). One
  /// probe of a cache line where std::unordered_map took a division and a
  /// node's pointer (the trails of 63 neighbours are recorded every step of
  /// a 64-drone swarm; docs/performance.md).
  struct Slot {
    std::uint64_t key;
    std::uint64_t sources;
  };
  std::vector<Slot> table_;
  std::size_t count_ = 0;
  /// The slot of key k, or of the empty slot where it would go (table_ not empty).
  std::size_t probe(std::uint64_t k) const noexcept;
  void grow();
};

enum class AStarStatus { kFound, kStartBlocked, kGoalBlocked, kNoPath, kLimitReached };
const char* to_string(AStarStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, AStarStatus s);

class AStar {
 public:
  explicit AStar(const AStarConfig& config = {});
  const AStarConfig& config() const noexcept { return config_; }

  /// 26-connected search from start to goal; `path` gets cell centres from
  /// start to goal, with the exact start and goal as first and last points.
  /// A start inside the inflation (or the clearance) but not in a sensed
  /// obstacle leaves through the inflated cells around it (each such step
  /// 20x the cost; only within one cell more than the nearest free cell,
  /// which must lie within 2 cells plus clearance + inflation): the path
  /// takes the shortest way out, and cannot tunnel through a gap the
  /// inflation closes farther off. A start in a sensed obstacle, or a blocked
  /// goal, is moved to the nearest free cell within 2 cells (with a
  /// clearance: 2 cells plus clearance + inflation). The searched box is
  /// made of whole cells of the lattice of edge `resolution` from the map's
  /// minimum corner, within `margin` of the start's and the goal's cells:
  /// the path between its ends depends on those two cells only. On a
  /// VoxelGrid of the same resolution the lattice is the grid's own, whose
  /// cells are read by index. Never throws.
  AStarStatus search(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, Vec3List& path);
  /// Give up (kLimitReached) once `budget` (not owned; nullptr = none)
  /// expires; polled at the start and every 16 expansions.
  void set_budget(const CpuBudget* budget) noexcept { budget_ = budget; }
  /// A region the search must keep out of: a vertical cylinder of this
  /// radius round `center`, reaching half_height above and below it [m]
  /// (infinite: a column through every height).
  struct Avoid {
    Vec3 center = Vec3::Zero();
    double radius = 0.0;
    double half_height = std::numeric_limits<double>::infinity();
  };
  /// Cells whose centre lies in any of `regions` (not owned; nullptr or
  /// empty = none) count as blocked, as if occupied: a caller that failed
  /// to pass somewhere asks for another way. The start and the goal are
  /// not exempt (keep them outside).
  void set_avoid(const std::vector<Avoid>* regions) noexcept {
    if (regions != avoid_) clear_memo();
    avoid_ = regions;
  }
  /// Cells whose centre lies below z_lo or above z_hi [m] count as blocked
  /// (the default: none). Keep the start and the goal inside.
  void set_altitude_band(double z_lo, double z_hi) noexcept {
    if (z_lo != z_lo_ || z_hi != z_hi_) clear_memo();
    z_lo_ = z_lo;
    z_hi_ = z_hi;
  }
  /// Unknown cells in `hints` (not owned; nullptr = none) are searched at
  /// the cost of seen free space (FreeHints). Keep them (and their active
  /// sources) unchanged while the memo is on, or clear it.
  void set_free_hints(const FreeHints* hints) noexcept {
    if (hints != hints_) clear_memo();
    hints_ = hints;
  }
  /// A start in a free cell within `radius` [m] of inflated cells (a drone
  /// on the inflation's edge, the map closed in around it) may leave
  /// through inflated (not sensed) cells within `radius` of its cell, each
  /// step there at the cost of a start inside the inflation; 0 (the
  /// default): a free start searches free cells only.
  void set_edge_leave(double radius) noexcept {
    if (radius != edge_leave_) clear_memo();
    edge_leave_ = radius;
  }
  /// Remember results: a search whose start and goal lie in the same
  /// lattice cells as an earlier one (same map, avoid regions and band)
  /// returns that search's path at once, with this start and goal at its
  /// ends. The rebound loop of a replan asks for the same way round the same
  /// trunk many times over. Only valid while the map does not change: call
  /// clear_memo() whenever it may have (LocalPlanner does at every plan()).
  /// Searches stopped by the budget are not remembered. With the memo on,
  /// the map states a search reads also stay cached for the next searches
  /// (until clear_memo()). Off by default.
  void set_memo(bool on) noexcept {
    memo_on_ = on;
    clear_memo();
  }
  void clear_memo() noexcept {
    invalidate_cache();
    memo_.clear();
    memo_points_.clear();
    memo_hits_ = 0;
  }
  /// Searches answered from the memo since the last clear_memo().
  int memo_hits() const noexcept { return memo_hits_; }
  /// Size the search buffers for boxes of up to `cells` cells (capped at
  /// 4M), and the memo for 256 searches of 64 cells on average. From then
  /// on the search buffers never grow: a larger box is searched with half
  /// the margin, or given up (kLimitReached); only a memo of longer paths
  /// grows once. The buffers are made resident here (16 bytes a cell):
  /// first touches inside a search would spend the caller's CPU budget on
  /// page faults (at the planner's 2 ms budget this cost E5 4 s of flight,
  /// docs/performance.md). Never throws.
  void reserve(std::int64_t cells) noexcept;
  int last_expansions() const noexcept { return expansions_; }

 private:
  AStarStatus search_box(const map::OccupancyMap& map, const Vec3& start, const Vec3& goal, Vec3List& path);
  // Cell arguments below are in frame coordinates (see frame_lo_).
  bool blocked(const map::OccupancyMap& map, int x, int y, int z);
  bool blocked(const map::OccupancyMap& map, int x, int y, int z, std::size_t idx);  ///< idx: the cell's index
  bool blocked_slow(const map::OccupancyMap& map, int x, int y, int z, std::size_t idx);
  void touch(std::size_t idx);        ///< reset a cell's search data when it is first met in this search
  void touch_cache(std::size_t idx);  ///< reset a cell's cached map states when they are stale
  /// The map at a cell's centre (cached): 1 free, 2 unknown, 3 occupied by
  /// the inflation only, 4 a sensed obstacle.
  unsigned char base_state(const map::OccupancyMap& map, int x, int y, int z);
  void invalidate_cache() noexcept;  ///< every cell's cached map states stale
  void next_generation() noexcept;   ///< every cell's search data stale
  /// Every buffer to `cells`, all stamps invalid; `resident`: pages mapped now.
  void resize_buffers(std::size_t cells, bool resident = false);
  /// Make the frame hold the lattice box [lo, hi) of `map` (re-framing, and
  /// so invalidating every cell, only when it does not already).
  void frame(const map::OccupancyMap& map, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
             const Eigen::Vector3i& map_cells);
  AStarConfig config_;
  // The frame: a box of the map's lattice (from its minimum corner, edge
  // `resolution`) that the node buffer covers, cell (x, y, z) of the frame
  // at x + dims_.x() * (y + dims_.y() * z). A search's box lies inside it;
  // the frame stays while the searches' boxes fit, so that the rebound
  // loop's searches round the same trunk meet the same memory (hot in the
  // cache) and, with the memo on, the cells' map states cached by earlier
  // searches (valid until clear_memo()).
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();        ///< frame size [cells]
  Eigen::Vector3i frame_lo_ = Eigen::Vector3i::Zero();    ///< frame's first cell in the map's lattice
  const map::OccupancyMap* frame_map_ = nullptr;          ///< the map the frame is of
  Box3 frame_bounds_;                                     ///< that map's bounds when framed
  // The current search's box: its minimum corner [m] and its first cell in
  // the frame. Cell centres are computed from the box's corner.
  Vec3 box_origin_ = Vec3::Zero();
  Eigen::Vector3i box_offset_ = Eigen::Vector3i::Zero();
  /// Centre of the frame's cell (x, y, z) [m].
  Vec3 centre(int x, int y, int z) const {
    return box_origin_ + (Eigen::Vector3d(x - box_offset_.x(), y - box_offset_.y(), z - box_offset_.z()) +
                          Vec3::Constant(0.5)) * config_.resolution;
  }
  // Per-cell data of capacity nodes_.size(), one 16-byte record per cell (a
  // search touches a cell's fields together: one cache line, not six).
  // From zeroed_alloc: every stamp 0 (invalid). Reserved buffers are
  // resident from reserve() on, so that no search inside a plan's CPU
  // budget waits for first-touch page faults; buffers grown by a search
  // (no reserve) are mapped as they are reached.
  struct Node {
    float g;                  ///< cost from the start (valid when stamp == generation_)
    unsigned stamp;           ///< search generation when g, parent and closed are valid
    unsigned cache_stamp;     ///< cache generation when state and base are valid
    unsigned char parent;     ///< step from the predecessor (index into the 26 steps), kNoParent none
    unsigned char state;      ///< 0 not queried, 1 free, 2 blocked, 3 unknown taken as free, 4 blocked by inflation / clearance only
    unsigned char base;       ///< base_state() cache (0: not queried)
    unsigned char closed;
  };
  static constexpr unsigned char kNoParent = 255;
  memory::ZeroedArray<Node> nodes_;  ///< capacity nodes_.size()
  /// With a clearance on a map of the search's resolution: the cells that
  /// hold the 10 clearance points of a cell's centre (offsets in cells).
  bool clear_cells_ = false;
  Eigen::Vector3i clear_offsets_[10];
  const map::VoxelGrid* grid_ = nullptr;  ///< the searched map when it is a VoxelGrid of this resolution
  unsigned generation_ = 0;
  unsigned cache_generation_ = 0;
  std::vector<std::pair<float, int>> heap_;
  int expansions_ = 0;
  const CpuBudget* budget_ = nullptr;
  const std::vector<Avoid>* avoid_ = nullptr;
  const FreeHints* hints_ = nullptr;
  double z_lo_ = -std::numeric_limits<double>::infinity();
  double z_hi_ = std::numeric_limits<double>::infinity();
  std::int64_t reserved_ = 0;  ///< capacity fixed by reserve() (0: grow as needed)
  struct MemoEntry {
    Eigen::Vector3i start, goal;  ///< lattice cells (relative to the map's minimum corner)
    AStarStatus status;
    std::size_t first, count;     ///< cell centres in memo_points_
  };
  bool memo_on_ = false;
  int memo_hits_ = 0;
  std::vector<MemoEntry> memo_;
  Vec3List memo_points_;
  Eigen::Vector3i leave_from_ = Eigen::Vector3i::Zero();  ///< start cell inside the inflation
  int leave_cells_ = 0;  ///< radius [cells] within which inflated cells are passable (0: none)
  double edge_leave_ = 0.0;  ///< set_edge_leave()
};

}  // namespace vcore::opt
