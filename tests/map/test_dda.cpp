// The depth camera's index walk (detail::walk_indices) visits exactly the
// cells of the general DDA walk (detail::walk_cells), in the same order, so
// that VoxelGrid::insert_ray on it gives the map the DDA walk gave; and the
// grid's calloc-backed storage copies, moves and refills like a vector.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "../../src/map/dda.hpp"
#include "vcore/map/voxel_grid.hpp"

using namespace vcore;
using namespace vcore::map;

namespace {

std::vector<std::int64_t> by_cells(const Eigen::Vector3d& g0, const Eigen::Vector3d& g1, const detail::Clip& clip,
                                   const Eigen::Vector3i& dims, std::vector<bool>& last) {
  std::vector<std::int64_t> out;
  detail::walk_cells(g0, g1, clip, dims, [&](const Eigen::Vector3i& c, bool l) {
    out.push_back(c[0] + std::int64_t(dims[0]) * (c[1] + std::int64_t(dims[1]) * c[2]));
    last.push_back(l);
    return true;
  });
  return out;
}

}  // namespace

TEST(Dda, IndexWalkVisitsTheCellsOfTheDdaWalkInOrder) {
  const Eigen::Vector3i dims(37, 23, 11);
  const Eigen::Vector3d ext = dims.cast<double>();
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> u(-5.0, 42.0);
  std::uniform_int_distribution<int> pick(0, 5);
  int walked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Eigen::Vector3d g0(u(rng), u(rng), u(rng)), g1(u(rng), u(rng), u(rng));
    // Axis-parallel and lattice-aligned cases too: ties of t_max, d = 0.
    switch (pick(rng)) {
      case 0: g1[1] = g0[1]; break;
      case 1: g1[0] = g0[0], g1[2] = g0[2]; break;
      case 2: g0 = g0.array().round(), g1 = g1.array().round(); break;
      case 3: g1 = g0 + Eigen::Vector3d(3, 3, 3); break;
      default: break;
    }
    detail::Clip clip;
    if (!detail::clip_segment(g0, g1, ext, clip)) continue;
    ++walked;
    std::vector<bool> last_a, last_b;
    const std::vector<std::int64_t> a = by_cells(g0, g1, clip, dims, last_a);
    std::vector<std::int64_t> b, b_xyz;
    detail::walk_indices(g0, g1, clip, dims, [&](std::int64_t i, int x, int y, int z, bool l) {
      b.push_back(i);
      b_xyz.push_back(x + std::int64_t(dims[0]) * (y + std::int64_t(dims[1]) * z));
      last_b.push_back(l);
    });
    ASSERT_EQ(a, b) << "segment (" << g0.transpose() << ") -> (" << g1.transpose() << ")";
    ASSERT_EQ(b, b_xyz) << "the coordinates passed are the index's";
    ASSERT_EQ(last_a, last_b);
  }
  EXPECT_GT(walked, 5000);
}

TEST(Dda, GridCopiesMovesAndRefills) {
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(0, 0, 0), Vec3(4, 3, 2));
  c.inflation = 0.25;
  VoxelGrid g(c);
  EXPECT_EQ(g.count(CellState::kUnknown), g.cell_count());
  g.insert_ray(Vec3(0.05, 1.5, 1.0), Vec3(3.0, 1.5, 1.0), true);
  const std::int64_t free_cells = g.count(CellState::kFree);
  EXPECT_GT(free_cells, 20);
  VoxelGrid copy = g;
  EXPECT_EQ(copy.count(CellState::kFree), free_cells);
  EXPECT_EQ(copy.state(Vec3(3.0, 1.5, 1.0)), CellState::kOccupied);
  EXPECT_EQ(copy.state(Vec3(3.0, 1.72, 1.0)), CellState::kOccupied) << "inflation copied";
  g.fill(CellState::kUnknown);
  EXPECT_EQ(g.count(CellState::kUnknown), g.cell_count());
  EXPECT_EQ(g.state(Vec3(3.0, 1.72, 1.0)), CellState::kUnknown) << "inflation cleared";
  EXPECT_EQ(copy.count(CellState::kFree), free_cells) << "the copy is its own";
  VoxelGrid moved = std::move(copy);
  EXPECT_EQ(moved.count(CellState::kFree), free_cells);
  g = moved;
  EXPECT_EQ(g.count(CellState::kOccupied), 1);
  g.fill(CellState::kFree);
  EXPECT_EQ(g.count(CellState::kFree), g.cell_count());
  EXPECT_EQ(g.raw_state(Vec3(1, 1, 1)), CellState::kFree);
}

// insert_ray against its definition, written out on the general DDA walk:
// every cell before the end that is unknown becomes free, the end cell
// (inside the bounds) becomes occupied on a hit. Many rays from a few
// origins, so that most of them cross space already known, on a grid whose
// top layer of cells reaches beyond the bounds.
TEST(Dda, InsertRayGivesTheMapOfItsDefinition) {
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(-1.03, -2.0, 0.0), Vec3(3.35, 1.77, 1.31));
  c.resolution = 0.1;
  c.inflation = 0.2;
  VoxelGrid fast(c), ref(c);
  const Vec3 lo = c.bounds.min();
  const Eigen::Vector3i dims = ref.dims();
  const double inv = 1.0 / c.resolution;  // as VoxelGrid scales (same rounding)
  const Eigen::Vector3d ext = (c.bounds.max() - lo) * inv;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto point = [&](double margin) {
    return Vec3(lo.x() - margin + u(rng) * (ext.x() * 0.1 + 2 * margin), lo.y() - margin + u(rng) * (ext.y() * 0.1 + 2 * margin),
                lo.z() - margin + u(rng) * (ext.z() * 0.1 + 2 * margin));
  };
  for (int frame = 0; frame < 40; ++frame) {
    const Vec3 origin = point(0.0);
    for (int r = 0; r < 300; ++r) {
      const Vec3 end = point(0.5);
      const bool hit = u(rng) < 0.3;
      fast.insert_ray(origin, end, hit);
      const Eigen::Vector3d g0 = (origin - lo) * inv, g1 = (end - lo) * inv;
      detail::Clip clip;
      if (!detail::clip_segment(g0, g1, ext, clip)) continue;
      const bool end_inside = clip.t1 >= 1.0;
      detail::walk_cells(g0, g1, clip, dims, [&](const Eigen::Vector3i& cell, bool last) {
        // The cell's centre, or a point of it inside the bounds (the top
        // layer of cells reaches beyond them).
        const Vec3 p = (lo + c.resolution * (cell.cast<double>() + Vec3::Constant(0.5)))
                           .cwiseMin(c.bounds.max() - Vec3::Constant(1e-7));
        if (last && end_inside) {
          if (hit) ref.set_occupied(p);
        } else if (ref.raw_state(p) == CellState::kUnknown) {
          ref.set_free(p);
        }
        return true;
      });
    }
    for (std::int64_t i = 0; i < ref.cell_count(); ++i)
      ASSERT_EQ(fast.raw_state_of(i), ref.raw_state_of(i)) << "cell " << i << " after frame " << frame;
    for (std::int64_t i = 0; i < ref.cell_count(); ++i)
      ASSERT_EQ(fast.state_of(i), ref.state_of(i)) << "inflated cell " << i << " after frame " << frame;
  }
  EXPECT_GT(ref.count(CellState::kFree), ref.cell_count() / 2) << "most space seen";
  EXPECT_GT(ref.count(CellState::kOccupied), 100);
  // A refill to unknown: rays mark cells again.
  fast.fill(CellState::kUnknown);
  fast.insert_ray(lo + Vec3(0.05, 0.05, 0.05), lo + Vec3(2.0, 1.5, 1.0), true);
  EXPECT_GT(fast.count(CellState::kFree), 20);
  EXPECT_EQ(fast.count(CellState::kOccupied), 1);
}
