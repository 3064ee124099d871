#pragma once
// One behavioural suite for every OccupancyMap implementation (one test
// suite runs against each of them). A test file specialises
// MapFactory<T>::make(const Scene&) and instantiates the suite:
//   INSTANTIATE_TYPED_TEST_SUITE_P(Name, MapLaws, ::testing::Types<T>);
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include "vcore/map/occupancy_map.hpp"

namespace vcore::map::maptest {

/// A scene both maps can express: cells aligned with multiples of the
/// resolution, a known-free box, occupied cells, unknown everywhere else.
struct Scene {
  double resolution = 0.1;
  double inflation = 0.0;
  Box3 bounds = Box3(Vec3(-2, -2, 0), Vec3(2, 2, 2));       ///< grid volume (dense maps)
  Box3 free_box = Box3(Vec3(-1.5, -1.5, 0.3), Vec3(1.5, 1.5, 1.7));  ///< cells inside are free
  Vec3List occupied;  ///< points whose cells are occupied
};

inline std::string describe(const Scene& s) {
  std::ostringstream os;
  os << "scene: res=" << s.resolution << " inflation=" << s.inflation << " occupied=" << s.occupied.size();
  return os.str();
}

/// Centre of the cell (aligned with multiples of res) holding p.
inline Vec3 cell_centre(const Vec3& p, double res) {
  return Vec3((std::floor(p.x() / res) + 0.5) * res, (std::floor(p.y() / res) + 0.5) * res,
              (std::floor(p.z() / res) + 0.5) * res);
}

template <class T>
struct MapFactory;  // static std::unique_ptr<OccupancyMap> make(const Scene&);

template <class T>
class MapLaws : public ::testing::Test {
 protected:
  static std::unique_ptr<OccupancyMap> make(const Scene& s) { return MapFactory<T>::make(s); }
};

TYPED_TEST_SUITE_P(MapLaws);

TYPED_TEST_P(MapLaws, ReportsResolutionAndInflation) {
  Scene s;
  s.inflation = 0.25;
  auto m = this->make(s);
  EXPECT_DOUBLE_EQ(m->resolution(), 0.1);
  EXPECT_DOUBLE_EQ(m->inflation(), 0.25);
}

TYPED_TEST_P(MapLaws, RawStateMatchesScene) {
  Scene s;
  s.occupied = {Vec3(0.05, 0.05, 1.05), Vec3(-1.05, 0.75, 0.45), Vec3(1.45, 1.45, 1.65)};
  auto m = this->make(s);
  SCOPED_TRACE(describe(s));
  for (const Vec3& p : s.occupied) {
    EXPECT_EQ(m->raw_state(p), CellState::kOccupied) << p.transpose();
    EXPECT_EQ(m->state(p), CellState::kOccupied) << p.transpose();
    EXPECT_TRUE(m->is_occupied(p));
  }
  // Seeded random points: inside the free box (and not an occupied cell)
  // free, elsewhere unknown.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-2.5, 2.5), uz(-0.5, 2.5);
  int n_free = 0, n_unknown = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(ux(rng), ux(rng), uz(rng));
    const Vec3 c = cell_centre(p, s.resolution);
    bool occ = false;
    for (const Vec3& o : s.occupied) occ |= (cell_centre(o, s.resolution) - c).norm() < 1e-6;
    if (occ) continue;
    const CellState expect = s.free_box.contains(c) ? CellState::kFree : CellState::kUnknown;
    (expect == CellState::kFree ? n_free : n_unknown)++;
    ASSERT_EQ(m->raw_state(p), expect) << "seed 7, i=" << i << " p=" << p.transpose();
    ASSERT_EQ(m->state(p), expect) << "seed 7, i=" << i << " p=" << p.transpose();
  }
  EXPECT_GT(n_free, 500);
  EXPECT_GT(n_unknown, 500);
}

TYPED_TEST_P(MapLaws, OutsideBoundsIsUnknown) {
  Scene s;
  s.occupied = {Vec3(0.05, 0.05, 1.05)};
  auto m = this->make(s);
  const Box3 b = m->bounds();
  // The bounds cover at least the known part of the scene.
  EXPECT_TRUE(b.contains(Vec3(-1.45, -1.45, 0.35)));
  EXPECT_TRUE(b.contains(Vec3(1.45, 1.45, 1.65)));
  for (const Vec3& p : {Vec3(100, 0, 1), Vec3(0, -100, 1), Vec3(0, 0, -50), Vec3(0, 0, 70),
                        Vec3(b.max().x() + 1.0, 0, 1)}) {
    EXPECT_FALSE(m->contains(p)) << p.transpose();
    EXPECT_EQ(m->state(p), CellState::kUnknown) << p.transpose();
    EXPECT_EQ(m->raw_state(p), CellState::kUnknown) << p.transpose();
  }
}

TYPED_TEST_P(MapLaws, InflationRadiusUsesCellCentreDistance) {
  Scene s;
  s.inflation = 0.25;  // 2.5 cells: no cell-centre distance equals it
  const Vec3 c(0.05, 0.05, 1.05);
  s.occupied = {c};
  auto m = this->make(s);
  SCOPED_TRACE(describe(s));
  for (int dx = -4; dx <= 4; ++dx)
    for (int dy = -4; dy <= 4; ++dy)
      for (int dz = -4; dz <= 4; ++dz) {
        const Vec3 off(dx * s.resolution, dy * s.resolution, dz * s.resolution);
        const Vec3 p = c + off;
        const bool inside = off.norm() <= s.inflation;
        ASSERT_EQ(m->state(p), inside ? CellState::kOccupied : CellState::kFree)
            << "offset cells (" << dx << "," << dy << "," << dz << ")";
        ASSERT_EQ(m->raw_state(p), (dx | dy | dz) ? CellState::kFree : CellState::kOccupied);
      }
  // Unknown cells next to an occupied one are reported occupied too.
  Scene e;
  e.inflation = 0.15;
  e.occupied = {Vec3(1.45, 0.05, 1.05)};  // last free-box cell in +x
  auto m2 = this->make(e);
  EXPECT_EQ(m2->raw_state(Vec3(1.55, 0.05, 1.05)), CellState::kUnknown);
  EXPECT_EQ(m2->state(Vec3(1.55, 0.05, 1.05)), CellState::kOccupied);
  EXPECT_EQ(m2->state(Vec3(1.75, 0.05, 1.05)), CellState::kUnknown);
}

TYPED_TEST_P(MapLaws, RaycastHitsFirstOccupiedCell) {
  Scene s;
  for (double y = -0.45; y < 0.5; y += 0.1)
    for (double z = 0.65; z < 1.5; z += 0.1) s.occupied.push_back(Vec3(0.55, y, z));  // wall x in [0.5, 0.6]
  s.occupied.push_back(Vec3(0.95, 0.05, 1.05));  // behind the wall
  auto m = this->make(s);
  const Vec3 from(-1.0, 0.05, 1.05), to(1.2, 0.05, 1.05);
  const RayHit h = m->raycast(from, to);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.state, CellState::kOccupied);
  EXPECT_NEAR(h.point.x(), 0.55, 1e-9);
  EXPECT_NEAR(h.point.y(), 0.05, 1e-9);
  EXPECT_NEAR(h.point.z(), 1.05, 1e-9);
  EXPECT_NEAR(h.distance, 1.55, 1e-9);
  // Reverse direction: the cell behind the wall is met first.
  const RayHit r = m->raycast(to, from);
  ASSERT_TRUE(r.hit);
  EXPECT_NEAR(r.point.x(), 0.95, 1e-9);
  EXPECT_NEAR(r.distance, 0.25, 1e-9);
  // A ray that stops before the wall meets nothing.
  const RayHit n = m->raycast(from, Vec3(0.4, 0.05, 1.05));
  EXPECT_FALSE(n.hit);
  EXPECT_NEAR(n.distance, 1.4, 1e-9);
  EXPECT_TRUE(n.point.isApprox(Vec3(0.4, 0.05, 1.05)));
  // With inflation the hit comes earlier, at the first inflated cell.
  s.inflation = 0.2;
  auto mi = this->make(s);
  const RayHit hi = mi->raycast(from, to);
  ASSERT_TRUE(hi.hit);
  EXPECT_NEAR(hi.point.x(), 0.35, 1e-9);
}

TYPED_TEST_P(MapLaws, RaycastAgreesWithDenseSampling) {
  // Law: samples before the hit cell are free; the hit cell is not free; a
  // ray without hit has only free samples.
  for (unsigned seed : {1u, 2u, 3u}) {
    Scene s;
    s.inflation = seed == 3 ? 0.15 : 0.0;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.4, 1.4), uz(0.4, 1.6);
    for (int i = 0; i < 60; ++i) s.occupied.push_back(Vec3(u(rng), u(rng), uz(rng)));
    auto m = this->make(s);
    int hits = 0;
    for (int k = 0; k < 200; ++k) {
      const Vec3 a(u(rng), u(rng), uz(rng)), b(u(rng), u(rng), uz(rng));
      if (m->state(a) != CellState::kFree) continue;
      const RayHit h = m->raycast(a, b);
      const double len = (b - a).norm();
      const double free_until = h.hit ? h.distance - 0.87 * s.resolution : len;
      for (double t = 0; t <= free_until; t += s.resolution / 7)
        ASSERT_EQ(m->state(a + (b - a) * (t / len)), CellState::kFree)
            << "seed " << seed << " ray " << k << " t=" << t << " " << describe(s);
      if (h.hit) {
        ++hits;
        ASSERT_NE(m->state(h.point), CellState::kFree) << "seed " << seed << " ray " << k;
        ASSERT_LE(h.distance, len + 0.87 * s.resolution);
      }
    }
    EXPECT_GT(hits, 10) << "seed " << seed;
  }
}

TYPED_TEST_P(MapLaws, UnknownStopsRayUnlessUnknownIsFree) {
  Scene s;
  s.occupied = {Vec3(1.85, 0.05, 1.05)};  // beyond the free box, in unknown space
  auto m = this->make(s);
  const Vec3 from(0.05, 0.05, 1.05), to(2.5, 0.05, 1.05);
  const RayHit h = m->raycast(from, to);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.state, CellState::kUnknown);
  EXPECT_NEAR(h.point.x(), 1.55, 1e-9);  // first cell outside the free box
  EXPECT_NEAR(h.distance, 1.5, 1e-9);
  const RayHit u = m->raycast(from, to, true);
  ASSERT_TRUE(u.hit);
  EXPECT_EQ(u.state, CellState::kOccupied);
  EXPECT_NEAR(u.point.x(), 1.85, 1e-9);
  // Through unknown space only (no occupied cell): no hit when unknown is free.
  const RayHit v = m->raycast(from, Vec3(0.05, 3.0, 1.05), true);
  EXPECT_FALSE(v.hit);
  // Starting far outside the map: unknown at once.
  const RayHit w = m->raycast(Vec3(50, 0.05, 1.05), from);
  EXPECT_TRUE(w.hit);
  EXPECT_EQ(w.state, CellState::kUnknown);
  const RayHit x = m->raycast(Vec3(50, 0.05, 1.05), from, true);
  EXPECT_TRUE(x.hit);
  EXPECT_EQ(x.state, CellState::kOccupied);
  EXPECT_NEAR(x.point.x(), 1.85, 1e-9);
}

REGISTER_TYPED_TEST_SUITE_P(MapLaws, ReportsResolutionAndInflation, RawStateMatchesScene,
                            OutsideBoundsIsUnknown, InflationRadiusUsesCellCentreDistance,
                            RaycastHitsFirstOccupiedCell, RaycastAgreesWithDenseSampling,
                            UnknownStopsRayUnlessUnknownIsFree);

}  // namespace vcore::map::maptest
