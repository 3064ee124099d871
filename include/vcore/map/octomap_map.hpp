#pragma once
/// @file octomap_map.hpp
/// OccupancyMap over an octomap::OcTree (target vcore::octomap). A cell with
/// no node is unknown; a node is occupied when OctoMap says so
/// (OcTree::isNodeOccupied: log-odds above the tree's occupancy threshold).
///
/// Inflation (paper section III-A: planners treat the drone as a point): a
/// point is occupied when the centre of an occupied leaf cell (at tree
/// resolution; pruned nodes count as all their cells) lies within
/// inflation() of the centre of the point's cell. The query walks the tree
/// once over the cube around the point and skips every subtree whose maximum
/// occupancy is below the threshold, so free space is cheap to query.
///
/// The tree is shared; when the caller modifies it, call refresh() before the
/// next query (bounds are cached, inner nodes must be up to date).
/// Not thread-safe against concurrent modification of the tree.
#include <octomap/OcTree.h>

#include <memory>
#include <string>

#include "vcore/map/occupancy_map.hpp"

namespace vcore::map {

class OctoMapMap final : public OccupancyMap {
 public:
  /// Wrap `tree` (not null; throws InvalidArgument otherwise). `inflation`
  /// [m] >= 0 and finite (ConfigError "OctoMapMap.inflation" otherwise).
  /// Updates the tree's inner-node occupancy (OcTree::updateInnerOccupancy).
  explicit OctoMapMap(std::shared_ptr<octomap::OcTree> tree, double inflation = 0.0);

  /// Load a .bt (binary) or .ot (full) OctoMap file. Throws
  /// vcore::BackendError naming the path when the file is missing or is not
  /// an OcTree OctoMap can read.
  static OctoMapMap load(const std::string& path, double inflation = 0.0);

  // OccupancyMap
  CellState state(const Vec3& p) const override;
  CellState raw_state(const Vec3& p) const override;
  double resolution() const override { return resolution_; }
  /// Bounding box of the tree's nodes grown by inflation() and rounded out to
  /// whole cells (empty box for an empty tree).
  Box3 bounds() const override { return bounds_; }
  /// Steps the tree's cells (3-D DDA, Amanatides-Woo); same conventions as
  /// VoxelGrid::raycast (the hit point is the centre of the first non-free
  /// cell; leaving bounds() counts as meeting the unknown cell just outside).
  RayHit raycast(const Vec3& from, const Vec3& to, bool unknown_is_free = false) const override;
  double inflation() const override { return inflation_; }

  /// Recompute cached bounds and inner-node occupancy after the tree changed.
  void refresh();

  const octomap::OcTree& tree() const noexcept { return *tree_; }
  const std::shared_ptr<octomap::OcTree>& tree_ptr() const noexcept { return tree_; }

 private:
  struct Key {
    int k[3];
  };
  bool key_of(const Vec3& p, Key& key) const;
  CellState raw_state_key(const Key& key) const;
  CellState state_key(const Key& key) const;

  std::shared_ptr<octomap::OcTree> tree_;
  double resolution_ = 0.1;
  double inflation_ = 0.0;
  int reach_ = 0;              ///< inflation radius in whole cells
  double reach2_ = 0.0;        ///< (inflation / resolution)^2 [cells^2]
  Box3 bounds_;
  int key_min_[3] = {0, 0, 0};  ///< key box of bounds_ (inclusive)
  int key_max_[3] = {-1, -1, -1};
};

}  // namespace vcore::map
