// OctoMapMap: the shared OccupancyMap suite, file loading and the facts of
// the geb079 building scan the flight tests rely on.
#include <gtest/gtest.h>

#include <octomap/OcTree.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "map_suite.hpp"
#include "vcore/core/error.hpp"
#include "vcore/map/octomap_map.hpp"

using namespace vcore;
using namespace vcore::map;

namespace vcore::map::maptest {
template <>
struct MapFactory<OctoMapMap> {
  static std::shared_ptr<octomap::OcTree> tree(const Scene& s) {
    auto t = std::make_shared<octomap::OcTree>(s.resolution);
    const Vec3 lo = s.free_box.min(), hi = s.free_box.max();
    for (double z = lo.z() + s.resolution / 2; z < hi.z(); z += s.resolution)
      for (double y = lo.y() + s.resolution / 2; y < hi.y(); y += s.resolution)
        for (double x = lo.x() + s.resolution / 2; x < hi.x(); x += s.resolution)
          t->setNodeValue(x, y, z, -2.0f, true);
    for (const Vec3& p : s.occupied) t->setNodeValue(p.x(), p.y(), p.z(), 2.0f, true);
    return t;
  }
  static std::unique_ptr<OccupancyMap> make(const Scene& s) {
    return std::make_unique<OctoMapMap>(tree(s), s.inflation);
  }
};
INSTANTIATE_TYPED_TEST_SUITE_P(OctoMap, MapLaws, ::testing::Types<OctoMapMap>);
}  // namespace vcore::map::maptest

namespace {

const std::string kGeb = VCORE_DATA_DIR "/geb079.bt";

std::filesystem::path temp_dir() {
  auto d = std::filesystem::temp_directory_path() / ("vcore_test_octomap_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

TEST(OctoMapMap, RejectsBadArguments) {
  EXPECT_THROW(OctoMapMap(nullptr, 0.0), InvalidArgument);
  auto t = std::make_shared<octomap::OcTree>(0.1);
  try {
    OctoMapMap m(t, -0.5);
    ADD_FAILURE() << "negative inflation accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "OctoMapMap.inflation");
  }
  // An empty tree: everything unknown, rays stop at once.
  OctoMapMap m(t, 0.2);
  EXPECT_EQ(m.state(Vec3(0, 0, 0)), CellState::kUnknown);
  EXPECT_TRUE(m.raycast(Vec3(0, 0, 0), Vec3(1, 0, 0)).hit);
  EXPECT_FALSE(m.raycast(Vec3(0, 0, 0), Vec3(1, 0, 0), true).hit);
}

TEST(OctoMapMap, MissingFileThrowsNamingThePath) {
  const std::string path = "/nonexistent/dir/no_such_map.bt";
  try {
    OctoMapMap::load(path);
    ADD_FAILURE() << "no error";
  } catch (const BackendError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // A file that is not an octree.
  const auto bad = temp_dir() / "not_a_map.bt";
  std::ofstream(bad) << "hello\nworld\n";
  try {
    OctoMapMap::load(bad.string());
    ADD_FAILURE() << "no error";
  } catch (const BackendError& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(bad.parent_path());
}

TEST(OctoMapMap, LoadsBinaryAndFullFiles) {
  maptest::Scene s;
  s.occupied = {Vec3(0.05, 0.05, 1.05), Vec3(-1.05, 0.75, 0.45)};
  auto tree = maptest::MapFactory<OctoMapMap>::tree(s);
  tree->updateInnerOccupancy();
  const auto dir = temp_dir();
  const std::string bt = (dir / "scene.bt").string(), ot = (dir / "scene.ot").string();
  ASSERT_TRUE(tree->writeBinary(bt));
  ASSERT_TRUE(tree->write(ot));
  OctoMapMap ref(tree, 0.15);
  for (const std::string& path : {bt, ot}) {
    OctoMapMap m = OctoMapMap::load(path, 0.15);
    EXPECT_DOUBLE_EQ(m.resolution(), 0.1) << path;
    EXPECT_TRUE(m.bounds().isApprox(ref.bounds())) << path;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.8, 1.8), uz(0.0, 2.0);
    for (int k = 0; k < 2000; ++k) {
      const Vec3 p(u(rng), u(rng), uz(rng));
      ASSERT_EQ(m.state(p), ref.state(p)) << path << " seed 3 k=" << k << " p=" << p.transpose();
      ASSERT_EQ(m.raw_state(p), ref.raw_state(p)) << path << " seed 3 k=" << k;
    }
  }
  std::filesystem::remove_all(dir);
}

class Geb079 : public ::testing::Test {
 protected:
  // The scan ships in data/: a missing or unreadable file fails every test
  // of the suite (it is never a skip).
  static void SetUpTestSuite() {
    try {
      map_ = std::make_unique<OctoMapMap>(OctoMapMap::load(kGeb, 0.0));
      inflated_ = std::make_unique<OctoMapMap>(map_->tree_ptr(), 0.3);
    } catch (const std::exception& e) {
      load_error_ = e.what();
    }
  }
  void SetUp() override { ASSERT_TRUE(map_ && inflated_) << "cannot load " << kGeb << ": " << load_error_; }
  static void TearDownTestSuite() {
    inflated_.reset();
    map_.reset();
  }
  static std::unique_ptr<OctoMapMap> map_, inflated_;
  static std::string load_error_;
};
std::unique_ptr<OctoMapMap> Geb079::map_, Geb079::inflated_;
std::string Geb079::load_error_;

TEST_F(Geb079, ResolutionAndBounds) {
  EXPECT_DOUBLE_EQ(map_->resolution(), 0.08);
  const Box3 b = map_->bounds();
  EXPECT_NEAR(b.min().x(), -8.0, 0.01);
  EXPECT_NEAR(b.max().x(), 30.96, 0.01);
  EXPECT_NEAR(b.min().y(), -7.52, 0.01);
  EXPECT_NEAR(b.max().y(), 7.44, 0.01);
  EXPECT_NEAR(b.min().z(), -0.32, 0.01);
  EXPECT_NEAR(b.max().z(), 2.80, 0.01);
  // Inflation grows the bounds by whole cells.
  EXPECT_NEAR(inflated_->bounds().max().x(), 30.96 + 0.24, 0.01);
}

TEST_F(Geb079, CorridorCentreLineIsFreeOrUnknownNeverOccupied) {
  // Along y = 0, z = 1 from x = -6 to x = 27 no cell is occupied; most are
  // known free (the scan has holes, ~18 % unknown at z = 1, ~3 % at z = 0.5).
  int n = 0, n_free = 0, n_free_low = 0;
  for (double x = -6.0; x <= 27.0; x += 0.04, ++n) {
    const CellState s = map_->raw_state(Vec3(x, 0.0, 1.0));
    ASSERT_NE(s, CellState::kOccupied) << "x=" << x;
    ASSERT_NE(inflated_->state(Vec3(x, 0.0, 1.0)), CellState::kOccupied) << "x=" << x << " inflation 0.3";
    n_free += s == CellState::kFree;
    n_free_low += map_->raw_state(Vec3(x, 0.0, 0.5)) == CellState::kFree;
  }
  EXPECT_GT(double(n_free) / n, 0.75);
  EXPECT_GT(double(n_free_low) / n, 0.95);
  // The corridor's ends are walls.
  EXPECT_EQ(map_->raw_state(Vec3(-6.40, 0.0, 1.0)), CellState::kOccupied);
  EXPECT_EQ(map_->raw_state(Vec3(30.94, 0.0, 1.0)), CellState::kOccupied);
}

TEST_F(Geb079, WallsAtAboutOnePointTwoMetres) {
  // For most x along the corridor the first occupied cell beside the centre
  // line at z = 1 is at |y| in [0.9, 1.6] (mean about +1.17 and -1.26).
  int n = 0, left = 0, right = 0;
  for (double x = -6.0; x <= 27.0; x += 0.08, ++n) {
    double yp = NAN, yn = NAN;
    for (double y = 0.0; y < 2.0; y += 0.04)
      if (map_->raw_state(Vec3(x, y, 1.0)) == CellState::kOccupied) { yp = y; break; }
    for (double y = 0.0; y > -2.0; y -= 0.04)
      if (map_->raw_state(Vec3(x, y, 1.0)) == CellState::kOccupied) { yn = y; break; }
    left += yp >= 0.9 && yp <= 1.6;
    right += yn <= -0.9 && yn >= -1.6;
  }
  EXPECT_GT(double(left) / n, 0.7) << left << " of " << n;
  EXPECT_GT(double(right) / n, 0.7) << right << " of " << n;
}

TEST_F(Geb079, StraightFlightAlongCorridorWithUnknownAsFree) {
  const Vec3 a(-5.5, 0.0, 1.0), b(29.5, 0.0, 1.0);
  const RayHit h = inflated_->raycast(a, b, true);
  EXPECT_FALSE(h.hit) << "hit " << h.state << " at " << h.point.transpose();
  // Unknown stops the ray: the first hole on the centre line is near x = -1.5.
  const RayHit u = map_->raycast(a, b, false);
  ASSERT_TRUE(u.hit);
  EXPECT_EQ(u.state, CellState::kUnknown);
  EXPECT_NEAR(u.point.x(), -1.48, 0.1);
  // Across the corridor a ray meets the wall.
  const RayHit w = map_->raycast(Vec3(5.0, 0.0, 1.0), Vec3(5.0, 3.0, 1.0), true);
  ASSERT_TRUE(w.hit);
  EXPECT_EQ(w.state, CellState::kOccupied);
  EXPECT_NEAR(w.point.y(), 1.16, 0.1);
}

TEST_F(Geb079, InflatedStateMatchesOffsetSphere) {
  // Law: the tree-walking inflation query equals checking every cell of the
  // offset sphere with raw_state.
  const double r = 0.2, res = 0.08;
  OctoMapMap m(map_->tree_ptr(), r);
  const int reach = int(std::floor(r / res));
  const unsigned seed = 17;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-6.0, 29.0), uy(-1.6, 1.6), uz(0.0, 2.6);
  int n_occ = 0;
  for (int k = 0; k < 1500; ++k) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    const Vec3 c = maptest::cell_centre(p, res);
    bool near = false;
    for (int dz = -reach; dz <= reach && !near; ++dz)
      for (int dy = -reach; dy <= reach && !near; ++dy)
        for (int dx = -reach; dx <= reach && !near; ++dx)
          if (res * res * (dx * dx + dy * dy + dz * dz) <= r * r + 1e-9)
            near = map_->raw_state(c + res * Vec3(dx, dy, dz)) == CellState::kOccupied;
    const CellState expect = near ? CellState::kOccupied : map_->raw_state(p);
    n_occ += near;
    ASSERT_EQ(m.state(p), expect) << "seed " << seed << " k=" << k << " p=" << p.transpose();
  }
  EXPECT_GT(n_occ, 50);
}

}  // namespace
