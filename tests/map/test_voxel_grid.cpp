// VoxelGrid: the shared OccupancyMap suite plus depth-ray insertion,
// incremental inflation and config validation.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "../resident.hpp"
#include "map_suite.hpp"
#include "vcore/core/error.hpp"
#include "vcore/map.hpp"

using namespace vcore;
using namespace vcore::map;

namespace vcore::map::maptest {
template <>
struct MapFactory<VoxelGrid> {
  static std::unique_ptr<OccupancyMap> make(const Scene& s) {
    VoxelGridConfig c;
    c.bounds = s.bounds;
    c.resolution = s.resolution;
    c.inflation = s.inflation;
    auto g = std::make_unique<VoxelGrid>(c);
    const Vec3 lo = s.free_box.min(), hi = s.free_box.max();
    for (double z = lo.z() + s.resolution / 2; z < hi.z(); z += s.resolution)
      for (double y = lo.y() + s.resolution / 2; y < hi.y(); y += s.resolution)
        for (double x = lo.x() + s.resolution / 2; x < hi.x(); x += s.resolution) g->set_free(Vec3(x, y, z));
    for (const Vec3& p : s.occupied) g->set_occupied(p);
    return g;
  }
};
INSTANTIATE_TYPED_TEST_SUITE_P(VoxelGrid, MapLaws, ::testing::Types<VoxelGrid>);
}  // namespace vcore::map::maptest

namespace {

VoxelGridConfig small_config(double inflation = 0.0) {
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(-2, -2, 0), Vec3(2, 2, 2));
  c.resolution = 0.1;
  c.inflation = inflation;
  return c;
}

TEST(VoxelGrid, StartsUnknownAndIndexRoundTrips) {
  VoxelGrid g(small_config());
  EXPECT_EQ(g.dims(), Eigen::Vector3i(40, 40, 20));
  EXPECT_EQ(g.cell_count(), 40 * 40 * 20);
  EXPECT_EQ(g.count(CellState::kUnknown), g.cell_count());
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::int64_t> u(0, g.cell_count() - 1);
  for (int k = 0; k < 500; ++k) {
    const std::int64_t i = u(rng);
    ASSERT_EQ(g.index_of(g.center_of(i)), i) << "seed 11 k=" << k;
  }
  EXPECT_GE(g.index_of(Vec3(2, 2, 2)), 0);  // the max corner belongs to the grid
  EXPECT_GE(g.index_of(Vec3(-2, -2, 0)), 0);
  EXPECT_EQ(g.index_of(Vec3(2.0001, 0, 1)), -1);
  EXPECT_EQ(g.index_of(Vec3(0, 0, std::numeric_limits<double>::quiet_NaN())), -1);
  g.fill(CellState::kFree);
  EXPECT_EQ(g.count(CellState::kFree), g.cell_count());
}

TEST(VoxelGrid, WritesOutsideBoundsAreIgnored) {
  VoxelGrid g(small_config(0.2));
  g.set_occupied(Vec3(5, 0, 1));
  g.set_free(Vec3(0, 0, -1));
  g.insert_ray(Vec3(5, 5, 5), Vec3(6, 6, 6), true);
  EXPECT_EQ(g.count(CellState::kUnknown), g.cell_count());
  // Occupied cell at the border inflates only the inside.
  g.set_occupied(Vec3(1.95, 0.05, 1.05));
  EXPECT_EQ(g.state(Vec3(1.75, 0.05, 1.05)), CellState::kOccupied);
  EXPECT_EQ(g.state(Vec3(2.05, 0.05, 1.05)), CellState::kUnknown);  // outside
}

TEST(VoxelGrid, InsertRayClearsFreeAndMarksHit) {
  VoxelGrid g(small_config());
  const Vec3 o(-1.05, 0.05, 1.05), e(1.05, 0.05, 1.05);
  g.insert_ray(o, e, true);
  EXPECT_EQ(g.raw_state(e), CellState::kOccupied);
  EXPECT_EQ(g.count(CellState::kOccupied), 1);
  EXPECT_EQ(g.count(CellState::kFree), 21);  // x cells -1.05 .. 0.95
  for (double x = -1.05; x < 1.0; x += 0.1) EXPECT_EQ(g.raw_state(Vec3(x, 0.05, 1.05)), CellState::kFree) << x;
  // Space behind the hit and beside the ray stays unknown.
  EXPECT_EQ(g.raw_state(Vec3(1.15, 0.05, 1.05)), CellState::kUnknown);
  EXPECT_EQ(g.raw_state(Vec3(0.05, 0.15, 1.05)), CellState::kUnknown);
  EXPECT_EQ(g.raw_state(Vec3(-1.15, 0.05, 1.05)), CellState::kUnknown);
  // A ray without hit frees up to but not including its end cell.
  g.insert_ray(Vec3(0.05, -1.05, 0.55), Vec3(0.05, 0.55, 0.55), false);
  EXPECT_EQ(g.raw_state(Vec3(0.05, 0.45, 0.55)), CellState::kFree);
  EXPECT_EQ(g.raw_state(Vec3(0.05, 0.55, 0.55)), CellState::kUnknown);
}

TEST(VoxelGrid, InsertRayKeepsOccupiedCells) {
  VoxelGrid g(small_config(0.1));
  g.set_occupied(Vec3(0.05, 0.05, 1.05));
  g.insert_ray(Vec3(-1, 0.05, 1.05), Vec3(1, 0.05, 1.05), false);
  EXPECT_EQ(g.raw_state(Vec3(0.05, 0.05, 1.05)), CellState::kOccupied);
  EXPECT_EQ(g.raw_state(Vec3(-0.05, 0.05, 1.05)), CellState::kFree);
  EXPECT_EQ(g.state(Vec3(-0.05, 0.05, 1.05)), CellState::kOccupied);  // inflated
}

TEST(VoxelGrid, InsertRayClipsToBounds) {
  VoxelGrid g(small_config());
  // From outside to inside: the hit is marked, the inside part is cleared.
  g.insert_ray(Vec3(-5, 0.05, 1.05), Vec3(-1.55, 0.05, 1.05), true);
  EXPECT_EQ(g.raw_state(Vec3(-1.55, 0.05, 1.05)), CellState::kOccupied);
  EXPECT_EQ(g.raw_state(Vec3(-1.95, 0.05, 1.05)), CellState::kFree);
  EXPECT_EQ(g.count(CellState::kFree), 4);
  // From inside to outside: cleared up to the border, no hit.
  g.insert_ray(Vec3(0.05, 0.05, 0.25), Vec3(0.05, 0.05, 5.0), true);
  EXPECT_EQ(g.raw_state(Vec3(0.05, 0.05, 1.95)), CellState::kFree);
  EXPECT_EQ(g.count(CellState::kOccupied), 1);
}

TEST(VoxelGrid, RandomRaysLeaveNoUnknownBeforeTheHit) {
  const unsigned seed = 5;
  VoxelGrid g(small_config());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.9, 1.9), uz(0.1, 1.9);
  for (int k = 0; k < 300; ++k) {
    const Vec3 o(u(rng), u(rng), uz(rng)), e(u(rng), u(rng), uz(rng));
    g.insert_ray(o, e, true);
    ASSERT_EQ(g.raw_state(e), CellState::kOccupied) << "seed " << seed << " ray " << k;
    const double len = (e - o).norm();
    for (double t = 0; t < len - 0.18; t += 0.013)
      ASSERT_NE(g.raw_state(o + (e - o) * (t / len)), CellState::kUnknown)
          << "seed " << seed << " ray " << k << " t=" << t;
  }
}

TEST(VoxelGrid, PointCloudRespectsMaxRange) {
  VoxelGrid g(small_config());
  const Vec3 o(-1.05, 0.05, 1.05);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Vec3List cloud = {Vec3(-0.05, 0.05, 1.05),  // 1 m along +x
                          o + Vec3(0, 1.5, 0),      // 1.5 m along +y
                          Vec3(nan, 0, 1),          // skipped
                          o + Vec3(0, -3.0, 0)};    // 3 m along -y, beyond max_range
  g.insert_point_cloud(o, cloud, 2.0);
  EXPECT_EQ(g.raw_state(Vec3(-0.05, 0.05, 1.05)), CellState::kOccupied);  // 1 m: hit
  EXPECT_EQ(g.raw_state(o + Vec3(0, 1.5, 0)), CellState::kOccupied);      // 1.5 m: hit
  EXPECT_EQ(g.count(CellState::kOccupied), 2);                            // far point: no hit
  EXPECT_EQ(g.raw_state(o + Vec3(0, -1.9, 0)), CellState::kFree);         // cleared up to 2 m
  EXPECT_EQ(g.raw_state(o + Vec3(0, -2.1, 0)), CellState::kUnknown);     // not beyond
  // max_range <= 0 inserts nothing.
  VoxelGrid h(small_config());
  h.insert_point_cloud(o, cloud, 0.0);
  EXPECT_EQ(h.count(CellState::kUnknown), h.cell_count());
}

TEST(VoxelGrid, IncrementalInflationMatchesBruteForce) {
  for (unsigned seed : {21u, 22u}) {
    const double infl = seed == 21 ? 0.25 : 0.32;
    VoxelGridConfig c = small_config(infl);
    c.bounds = Box3(Vec3(0, 0, 0), Vec3(1.2, 1.0, 0.8));
    VoxelGrid g(c);
    g.fill(CellState::kFree);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::int64_t> u(0, g.cell_count() - 1);
    std::bernoulli_distribution occ(0.6);
    for (int k = 0; k < 400; ++k) {
      const Vec3 p = g.center_of(u(rng));
      if (occ(rng)) g.set_occupied(p); else g.set_free(p);
    }
    g.set_occupied(g.center_of(0));  // a corner cell
    std::vector<std::int64_t> occupied;
    for (std::int64_t i = 0; i < g.cell_count(); ++i)
      if (g.raw_state_of(i) == CellState::kOccupied) occupied.push_back(i);
    for (std::int64_t i = 0; i < g.cell_count(); ++i) {
      bool near = false;
      for (std::int64_t j : occupied) near |= (g.center_of(i) - g.center_of(j)).norm() <= infl + 1e-9;
      ASSERT_EQ(g.state_of(i), near ? CellState::kOccupied : CellState::kFree)
          << "seed " << seed << " inflation " << infl << " cell " << i;
      ASSERT_EQ(g.state(g.center_of(i)), g.state_of(i));
    }
  }
}

// Cells are stored in bricks of 4^3: a grid of 13 x 7 x 5 cells has padding
// cells in every axis, which no count, fill or state may show.
TEST(VoxelGrid, CountsAndStatesIgnoreTheBrickPadding) {
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(0, 0, 0), Vec3(1.3, 0.7, 0.5));
  c.resolution = 0.1;
  c.inflation = 0.1;
  VoxelGrid g(c);
  ASSERT_EQ(g.dims(), Eigen::Vector3i(13, 7, 5));
  ASSERT_EQ(g.cell_count(), 13 * 7 * 5);
  EXPECT_EQ(g.count(CellState::kUnknown), g.cell_count());
  for (CellState s : {CellState::kFree, CellState::kOccupied, CellState::kUnknown, CellState::kFree}) {
    g.fill(s);
    for (CellState t : {CellState::kFree, CellState::kOccupied, CellState::kUnknown})
      EXPECT_EQ(g.count(t), t == s ? g.cell_count() : 0) << int(s) << " " << int(t);
  }
  // Every cell its own: set one at a time, the others keep their state.
  std::int64_t occupied = 0;
  for (std::int64_t i = 0; i < g.cell_count(); i += 3) {
    g.set_occupied(g.center_of(i));
    ++occupied;
  }
  EXPECT_EQ(g.count(CellState::kOccupied), occupied);
  EXPECT_EQ(g.count(CellState::kFree), g.cell_count() - occupied);
  for (std::int64_t i = 0; i < g.cell_count(); ++i) {
    const Eigen::Vector3i d = g.dims();
    const int x = static_cast<int>(i % d.x()), y = static_cast<int>((i / d.x()) % d.y()), z = static_cast<int>(i / (d.x() * d.y()));
    ASSERT_EQ(g.raw_state_of(i), i % 3 == 0 ? CellState::kOccupied : CellState::kFree) << i;
    ASSERT_EQ(g.raw_cell_state(x, y, z), g.raw_state_of(i)) << i;
    ASSERT_EQ(g.cell_state(x, y, z), g.state_of(i)) << i;
    ASSERT_EQ(g.state(g.center_of(i)), g.state_of(i)) << i;
  }
}

// A grid's storage goes back to the system when the grid goes, however many
// grids came before (from calloc, a freed block would raise glibc's mmap
// threshold and the next grids would live on the heap: written in full by
// calloc and never returned; a 64-drone run held 2 GB after ten trials).
TEST(VoxelGrid, StorageIsReturnedWhenTheGridGoes) {
  if (vcore_test::resident_bytes() < 0) GTEST_SKIP() << "no /proc/self/statm";
  VoxelGridConfig c;
  c.bounds = Box3(Vec3(0, 0, 0), Vec3(20, 10, 3));  // 0.6 M cells: 0.6 MB codes + 1.2 MB counts
  c.resolution = 0.1;
  c.inflation = 0.3;
  // One grid first, unmeasured: under AddressSanitizer its shadow memory
  // (an eighth of the grid's storage, written when the grid is mapped and
  // unmapped) stays resident after the first grid goes, 400-530 KB
  // measured, and is reused by the next ones (every later round passed).
  // In a plain build it is one more grid before the measured ones.
  {
    VoxelGrid warm(c);
    warm.fill(CellState::kOccupied);
  }
  for (int k = 0; k < 6; ++k) {
    const long long before = vcore_test::resident_bytes();
    {
      VoxelGrid g(c);
      const long long empty = vcore_test::resident_bytes();
      EXPECT_LT(empty - before, 256 * 1024) << "round " << k << ": a new grid is not resident";
      g.fill(CellState::kOccupied);  // every code and count written
      EXPECT_GT(vcore_test::resident_bytes() - before, 1500 * 1024) << "round " << k;
    }
    EXPECT_LT(vcore_test::resident_bytes() - before, 256 * 1024) << "round " << k << ": the grid's pages went back";
  }
}

TEST(VoxelGrid, FillOccupiedThenFreeOneCell) {
  VoxelGrid g(small_config(0.1));
  g.fill(CellState::kOccupied);
  g.set_free(Vec3(0.05, 0.05, 1.05));
  EXPECT_EQ(g.raw_state(Vec3(0.05, 0.05, 1.05)), CellState::kFree);
  EXPECT_EQ(g.state(Vec3(0.05, 0.05, 1.05)), CellState::kOccupied);  // neighbours inflate it
  g.fill(CellState::kFree);
  EXPECT_EQ(g.state(Vec3(0.05, 0.05, 1.05)), CellState::kFree);
  g.set_occupied(Vec3(0.05, 0.05, 1.05));
  g.set_free(Vec3(0.05, 0.05, 1.05));  // clearing an occupied cell removes its inflation
  EXPECT_EQ(g.state(Vec3(0.15, 0.05, 1.05)), CellState::kFree);
}

void expect_config_error(const VoxelGridConfig& c, const std::string& field, const std::string& needle = "") {
  try {
    c.validate();
    ADD_FAILURE() << "no error for " << field;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    if (!needle.empty()) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(VoxelGrid g(c), ConfigError);
}

TEST(VoxelGrid, BadConfigNamesTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  VoxelGridConfig c = small_config();
  c.resolution = 0.0;
  expect_config_error(c, "VoxelGridConfig.resolution", "0");
  c.resolution = -0.1;
  expect_config_error(c, "VoxelGridConfig.resolution");
  c.resolution = nan;
  expect_config_error(c, "VoxelGridConfig.resolution");
  c = small_config(-0.1);
  expect_config_error(c, "VoxelGridConfig.inflation", "-0.1");
  c = small_config(nan);
  expect_config_error(c, "VoxelGridConfig.inflation");
  c = small_config(3.0);  // 30 cells
  expect_config_error(c, "VoxelGridConfig.inflation");
  c = small_config();
  c.bounds = Box3(Vec3(0, 0, 0), Vec3(1, -1, 1));
  expect_config_error(c, "VoxelGridConfig.bounds");
  c.bounds = Box3(Vec3(0, 0, 0), Vec3(1, inf, 1));
  expect_config_error(c, "VoxelGridConfig.bounds");
  c.bounds = Box3();  // empty
  expect_config_error(c, "VoxelGridConfig.bounds");
  c = small_config();
  c.bounds = Box3(Vec3(-1000, -1000, 0), Vec3(1000, 1000, 100));  // 2e10 cells at 0.1 m
  expect_config_error(c, "VoxelGridConfig.resolution", "2^31");
  EXPECT_NO_THROW(small_config(0.3).validate());
}

}  // namespace
