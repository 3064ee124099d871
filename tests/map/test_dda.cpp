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
    std::vector<std::int64_t> b;
    detail::walk_indices(g0, g1, clip, dims, [&](std::int64_t i, bool l) {
      b.push_back(i);
      last_b.push_back(l);
    });
    ASSERT_EQ(a, b) << "segment (" << g0.transpose() << ") -> (" << g1.transpose() << ")";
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
