// World shapes, forest generator, depth sensing and collision truth.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/scenario.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/truth.hpp"
#include "vcore/sim/world.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

World one_cylinder() {
  World w(Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3)));
  w.add(Cylinder{Vec2(5, 0), 1.0, 3.0});
  return w;
}

map::VoxelGrid make_grid(const Box3& b, double res = 0.1) {
  map::VoxelGridConfig c;
  c.bounds = b;
  c.resolution = res;
  return map::VoxelGrid(c);
}
}  // namespace

// --- rays -------------------------------------------------------------------

TEST(WorldRay, KnownDistanceToACylinder) {
  const World w = one_cylinder();
  // Straight at the axis: surface at x = 4.
  EXPECT_NEAR(w.ray_cast(Vec3(0, 0, 1), Vec3(1, 0, 0)), 4.0, 1e-12);
  // Offset by y = 0.6: enters at x = 5 - sqrt(1 - 0.36) = 4.2.
  EXPECT_NEAR(w.ray_cast(Vec3(0, 0.6, 1), Vec3(1, 0, 0)), 4.2, 1e-12);
  // Tangent-missing ray.
  EXPECT_EQ(w.ray_cast(Vec3(0, 1.01, 1), Vec3(1, 0, 0)), kInf);
  // Behind the origin.
  EXPECT_EQ(w.ray_cast(Vec3(0, 0, 1), Vec3(-1, 0, 0)), kInf);
  // Beyond max_range.
  EXPECT_EQ(w.ray_cast(Vec3(0, 0, 1), Vec3(1, 0, 0), 3.9), kInf);
  // Top cap from above: from (5, 0, 5) straight down hits z = 3 at distance 2.
  EXPECT_NEAR(w.ray_cast(Vec3(5, 0.3, 5), Vec3(0, 0, -1)), 2.0, 1e-12);
  // Passing over the top misses.
  EXPECT_EQ(w.ray_cast(Vec3(0, 0, 3.5), Vec3(1, 0, 0)), kInf);
  // A slanted ray: from (0,0,1) towards the cylinder side at 45 deg up:
  // horizontal distance 4 -> 3-D distance 4 sqrt(2), z = 5 > 3 -> over the top? no: z at
  // side = 1 + 4 = 5 > 3, so it misses the side, and the cap z = 3 is reached at
  // horizontal 2 (outside the disc). Miss.
  EXPECT_EQ(w.ray_cast(Vec3(0, 0, 1), Vec3(1, 0, 1).normalized()), kInf);
  // Shallower: 20 deg up, side at horizontal 4 with z = 1 + 4 tan 20 = 2.456 < 3: hit.
  const double a = 20.0 * M_PI / 180;
  EXPECT_NEAR(w.ray_cast(Vec3(0, 0, 1), Vec3(std::cos(a), 0, std::sin(a))), 4.0 / std::cos(a), 1e-12);
  // From inside: 0.
  EXPECT_EQ(w.ray_cast(Vec3(5, 0, 1), Vec3(1, 0, 0)), 0.0);
}

TEST(WorldRay, KnownDistanceToARotatedBox) {
  World w(Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3)));
  // A 2 x 2 x 3 box yawed 45 deg at (5, 0): its corner points at -x, at x = 5 - sqrt(2).
  w.add(Box{Vec3(5, 0, 1.5), Vec3(2, 2, 3), M_PI / 4});
  EXPECT_NEAR(w.ray_cast(Vec3(0, 0, 1), Vec3(1, 0, 0)), 5 - std::sqrt(2.0), 1e-12);
  // Along y = 0.5 it meets the face x' = -1 of the box frame: the face line is
  // x - 5 + y ... in world: face through corner (5 - sqrt2, 0) at 45 deg: x = 5 - sqrt2 + y.
  EXPECT_NEAR(w.ray_cast(Vec3(0, 0.5, 1), Vec3(1, 0, 0)), 5 - std::sqrt(2.0) + 0.5, 1e-12);
  EXPECT_EQ(w.ray_cast(Vec3(0, 1.5, 1), Vec3(1, 0, 0)), kInf);
  // Signed distance and inside agree with the geometry.
  EXPECT_NEAR(w.distance(Vec3(0, 0, 1)), 5 - std::sqrt(2.0), 1e-12);
  EXPECT_TRUE(w.inside(Vec3(5, 0, 1)));
  EXPECT_NEAR(w.distance(Vec3(5, 0, 1)), -1.0, 1e-12);
}

TEST(WorldRay, RandomRaysAgreeWithSignedDistanceMarching) {
  // Law: the analytic hit point lies on the surface (distance ~ 0) and every
  // point before it is outside.
  World w(Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3)));
  w.add(Cylinder{Vec2(2, 1), 0.7, 2.0});
  w.add(Box{Vec3(-3, 2, 1.0), Vec3(1.0, 3.0, 2.0), 0.3});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 o(4 * u(rng), 4 * u(rng), 1.5 + 1.5 * u(rng));
    if (w.inside(o)) continue;
    const Vec3 d = Vec3(u(rng), u(rng), 0.5 * u(rng)).normalized();
    const double t = w.ray_cast(o, d, 20);
    SCOPED_TRACE(::testing::Message() << "seed 7 sample " << k << " o " << o.transpose() << " d " << d.transpose());
    if (t == kInf) {
      for (double s = 0; s < 20; s += 0.05) ASSERT_GT(w.distance(o + s * d), -1e-9);
      continue;
    }
    ++hits;
    EXPECT_NEAR(w.distance(o + t * d), 0.0, 1e-9);
    for (double s = 0; s < t - 1e-6; s += 0.02) ASSERT_GT(w.distance(o + s * d), -1e-9);
  }
  EXPECT_GT(hits, 100);
}

// --- generator ----------------------------------------------------------------

TEST(WorldForest, RespectsMinGapAndKeepClearAndIsDeterministic) {
  WorldSpec spec;
  spec.bounds = Box3(Vec3(-5, -15, 0), Vec3(45, 15, 3));
  ForestSpec f;
  f.region_min = Vec2(4, -12);
  f.region_max = Vec2(32, 12);
  f.count = 70;
  f.radius_min = 0.25;
  f.radius_max = 0.45;
  f.min_gap = 0.8;
  f.keep_clear = 1.5;
  spec.generators.push_back(f);
  const Vec3List clear = {Vec3(0, -3, 1), Vec3(5, 0, 1), Vec3(20, 5, 1), Vec3(36, 3, 1)};
  for (std::uint64_t seed : {1ull, 2ull, 99ull}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    const World w = build_world(spec, seed, clear);
    ASSERT_EQ(w.generator_reports().size(), 1u);
    EXPECT_EQ(w.generator_reports()[0].placed, 70);
    const auto& c = w.cylinders();
    ASSERT_EQ(c.size(), 70u);
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_GE(c[i].center.x(), 4);
      EXPECT_LE(c[i].center.x(), 32);
      EXPECT_GE(c[i].radius, 0.25);
      EXPECT_LE(c[i].radius, 0.45);
      for (const Vec3& p : clear) EXPECT_GE((c[i].center - p.head<2>()).norm() - c[i].radius, 1.5);
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_GE((c[i].center - c[j].center).norm() - c[i].radius - c[j].radius, 0.8);
    }
    const World again = build_world(spec, seed, clear);
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_EQ(again.cylinders()[i].center, c[i].center);
      EXPECT_EQ(again.cylinders()[i].radius, c[i].radius);
    }
  }
  // Different seeds give different forests.
  EXPECT_NE(build_world(spec, 1, clear).cylinders()[0].center, build_world(spec, 2, clear).cylinders()[0].center);
}

TEST(WorldForest, GivesUpGracefullyWhenTheRegionIsFull) {
  WorldSpec spec;
  spec.bounds = Box3(Vec3(-5, -5, 0), Vec3(5, 5, 3));
  ForestSpec f;
  f.region_min = Vec2(0, 0);
  f.region_max = Vec2(2, 2);
  f.count = 50;
  f.radius_min = f.radius_max = 0.3;
  f.min_gap = 0.8;
  spec.generators.push_back(f);
  const World w = build_world(spec, 3, {});
  const GeneratorReport& r = w.generator_reports()[0];
  EXPECT_EQ(r.requested, 50);
  EXPECT_LT(r.placed, 50);
  EXPECT_GE(r.placed, 1);
  EXPECT_EQ(r.attempts, 200 * 50 + 1000);
}

TEST(WorldJitter, MovesTheBoxWithinItsRangeAndOnlyAlongJitteredAxes) {
  WorldSpec spec;
  spec.bounds = Box3(Vec3(-5, -15, 0), Vec3(45, 15, 3));
  ObstacleSpec o;
  o.type = ObstacleSpec::Type::kBox;
  o.center = Vec3(10, 0, 1.5);
  o.size = Vec3(0.5, 10, 3);
  o.jitter = Vec3(0, 1, 0);
  spec.obstacles.push_back(o);
  double lo = 1e9, hi = -1e9;
  for (std::uint64_t s = 0; s < 200; ++s) {
    const Box b = build_world(spec, s, {}).boxes()[0];
    EXPECT_EQ(b.center.x(), 10);
    EXPECT_EQ(b.center.z(), 1.5);
    EXPECT_LE(std::abs(b.center.y()), 1.0);
    lo = std::min(lo, b.center.y());
    hi = std::max(hi, b.center.y());
  }
  EXPECT_LT(lo, -0.8);
  EXPECT_GT(hi, 0.8);
}

// --- sensing ------------------------------------------------------------------

TEST(Sensing, SpaceBehindAnObstacleStaysUnknownAndTheSurfaceIsOccupied) {
  const World w = one_cylinder();
  map::VoxelGrid grid = make_grid(w.bounds());
  DepthCameraConfig dense;
  dense.ray_spacing_cells = 0.5;  // every cell within range is crossed by a ray
  DepthCamera cam(dense);
  const SenseResult r = cam.sense(w, Vec3(1.5, 0, 1), 0.0, grid);
  EXPECT_GT(r.rays, 10000);
  EXPECT_GT(r.hits, 10);
  using map::CellState;
  // In front of the trunk: free. On its near surface: occupied. Behind it (in its shadow): unknown.
  EXPECT_EQ(grid.raw_state(Vec3(3.0, 0, 1)), CellState::kFree);
  int surface = 0;
  for (double y = -0.15; y <= 0.15; y += 0.05)
    for (double x = 3.9; x <= 4.1; x += 0.05) surface += grid.raw_state(Vec3(x, y, 1.05)) == CellState::kOccupied;
  EXPECT_GT(surface, 3);
  EXPECT_EQ(grid.raw_state(Vec3(6.5, 0, 1)), CellState::kUnknown);
  EXPECT_EQ(grid.raw_state(Vec3(6.2, 0.3, 1.5)), CellState::kUnknown);
  // Beside the trunk within the view: free up to range (5 m from the camera).
  EXPECT_EQ(grid.raw_state(Vec3(5.5, 2.5, 1)), CellState::kFree);
  // Behind the camera: never seen.
  EXPECT_EQ(grid.raw_state(Vec3(0.0, 0, 1)), CellState::kUnknown);
  // Beyond range: unknown.
  EXPECT_EQ(grid.raw_state(Vec3(1.5 + 5.3 * std::cos(0.5), 5.3 * std::sin(0.5), 1)), CellState::kUnknown);
  // No cell inside the trunk (beyond its surface cells) is marked free.
  for (double x = 4.3; x < 6; x += 0.1)
    for (double y = -0.7; y < 0.7; y += 0.1)
      if (std::hypot(x - 5, y) < 0.8) {
        EXPECT_NE(grid.raw_state(Vec3(x, y, 1)), CellState::kFree) << x << " " << y;
      }
}

TEST(Sensing, FacesTheGivenYawAndFloorIsNotAnObstacle) {
  const World w = one_cylinder();
  map::VoxelGrid grid = make_grid(w.bounds());
  DepthCameraConfig dense;
  dense.ray_spacing_cells = 0.5;
  DepthCamera cam(dense);
  // Looking along -y: the trunk at +x is not seen.
  cam.sense(w, Vec3(1.5, 0, 1), -M_PI / 2, grid);
  EXPECT_EQ(grid.count(map::CellState::kOccupied), 0);
  EXPECT_EQ(grid.raw_state(Vec3(1.5, -3, 1)), map::CellState::kFree);
  EXPECT_EQ(grid.raw_state(Vec3(4.0, 0, 1)), map::CellState::kUnknown);
  // Floor cells seen from above are free (the floor is a bound, not an obstacle).
  EXPECT_EQ(grid.raw_state(Vec3(1.5, -3.0, 0.05)), map::CellState::kFree);
}

TEST(Sensing, CameraYawFollowsVelocityAndKeepsHeadingWhenHovering) {
  EXPECT_NEAR(camera_yaw(Vec3(0, 1, 0), 0.3), M_PI / 2, 1e-12);
  EXPECT_NEAR(camera_yaw(Vec3(-1, 0, 5), 0.3), M_PI, 1e-12);
  EXPECT_EQ(camera_yaw(Vec3(0.01, 0.0, 1.0), 0.3), 0.3);
}

TEST(Sensing, OccupiedCellsLieOnSurfacesAndFreeCellsOutsideObstacles) {
  // Laws: every occupied cell holds a true surface point (its centre is within
  // half a cell diagonal of a surface), no free cell lies inside an obstacle,
  // and a surface in view gets occupied cells.
  World w(Box3(Vec3(-2, -5, 0), Vec3(8, 5, 3)));
  w.add(Cylinder{Vec2(3, 1), 0.4, 3.0});
  w.add(Box{Vec3(3.5, -1.5, 1.5), Vec3(0.5, 2, 3), 0.4});
  w.add(Box{Vec3(2.5, 0.0, 0.3), Vec3(0.6, 0.6, 0.6), 0.0});  // low box, seen from above
  const double res = 0.1, half_diag = 0.5 * res * std::sqrt(3.0) + 1e-9;
  map::VoxelGrid grid = make_grid(w.bounds(), res);
  DepthCamera cam(DepthCameraConfig{});
  cam.sense(w, Vec3(0, 0, 1.2), 0.0, grid);
  cam.sense(w, Vec3(0.5, 0.2, 1.4), 0.1, grid);
  const Eigen::Vector3i d = grid.dims();
  std::int64_t occupied = 0, free = 0;
  for (std::int64_t i = 0; i < std::int64_t(d.x()) * d.y() * d.z(); ++i) {
    const map::CellState st = grid.raw_state(grid.center_of(i));
    const Vec3 c = grid.center_of(i);
    if (st == map::CellState::kOccupied) {
      ++occupied;
      EXPECT_LE(std::abs(w.distance(c)), half_diag) << "occupied cell at " << c.transpose();
    } else if (st == map::CellState::kFree) {
      ++free;
      EXPECT_GT(w.distance(c), -half_diag) << "free cell at " << c.transpose();
    }
  }
  EXPECT_GT(occupied, 200);
  EXPECT_GT(free, 10000);
  // The top of the low box (z = 0.6) is seen from above.
  EXPECT_EQ(grid.raw_state(Vec3(2.35, 0.05, 0.65)) == map::CellState::kOccupied ||
                grid.raw_state(Vec3(2.35, 0.05, 0.55)) == map::CellState::kOccupied ||
                grid.raw_state(Vec3(2.25, 0.05, 0.55)) == map::CellState::kOccupied ||
                grid.raw_state(Vec3(2.25, 0.05, 0.65)) == map::CellState::kOccupied,
            true);
}

TEST(Sensing, DefaultCameraHitsTheThinnestTrunkAtFullRangeAnywhereInView) {
  // Law behind the default ray spacing: a 0.25 m trunk whose near surface is
  // 4.7 m away is hit by several rays at any azimuth in the field of view.
  DepthCamera cam(DepthCameraConfig{});
  for (double az = -0.7; az <= 0.7; az += 0.0173) {
    World w(Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3)));
    w.add(Cylinder{Vec2(4.95 * std::cos(az), 4.95 * std::sin(az)), 0.25, 3.0});
    map::VoxelGrid grid = make_grid(w.bounds());
    const SenseResult r = cam.sense(w, Vec3(0, 0, 1), 0.0, grid);
    EXPECT_GE(r.hits, 4) << "azimuth " << az;
    EXPECT_GE(grid.count(map::CellState::kOccupied), 2) << "azimuth " << az;
  }
}

TEST(Sensing, NearThinningMarksTheSameObstacleCells) {
  World w(Box3(Vec3(-2, -5, 0), Vec3(8, 5, 3)));
  w.add(Cylinder{Vec2(1.2, 0.3), 0.3, 3.0});   // near: inside the thinned zone
  w.add(Box{Vec3(4, -1, 1.5), Vec3(0.4, 2, 3), 0.2});
  DepthCameraConfig thin, full;
  full.near_thinning = false;
  map::VoxelGrid a = make_grid(w.bounds()), b = make_grid(w.bounds());
  DepthCamera(thin).sense(w, Vec3(0, 0, 1), 0.0, a);
  DepthCamera(full).sense(w, Vec3(0, 0, 1), 0.0, b);
  EXPECT_EQ(a.count(map::CellState::kOccupied), b.count(map::CellState::kOccupied));
  // Thinning skips only redundant near cells: nearly the same free volume.
  EXPECT_GT(a.count(map::CellState::kFree), 0.9 * b.count(map::CellState::kFree));
}

// Within resolution / step of the camera neighbouring rays are at most one
// cell apart: every cell in view there is cleared in one frame, with or
// without near-field thinning. Before 2026-12-24 the thinning started the
// odd rays at range / 2: a cell straight ahead, 0.46 m from a drone in open
// air, stayed unknown and its plans failed "unseen space within the
// stopping distance".
TEST(Sensing, EveryCellInViewIsClearedWithinTheCoverDistance) {
  World w(Box3(Vec3(-2, -8, 0), Vec3(12, 8, 3)));
  DepthCameraConfig thin, full;
  full.near_thinning = false;
  const double cover = thin.resolution / (thin.ray_spacing_cells * thin.resolution / thin.range);
  const double h = 0.5 * thin.fov_h_deg * M_PI / 180.0 - 0.05, tv = std::tan(0.5 * thin.fov_v_deg * M_PI / 180.0);
  for (const Vec3& cam : {Vec3(0.807157, -3, 1), Vec3(0.5, 0.25, 1.05), Vec3(3.456, -0.95, 0.95)}) {
    map::VoxelGrid a = make_grid(w.bounds()), b = make_grid(w.bounds());
    DepthCamera(thin).sense(w, cam, 0.0, a);
    DepthCamera(full).sense(w, cam, 0.0, b);
    int checked = 0;
    for (std::int64_t id = 0; id < a.cell_count(); ++id) {
      const Vec3 c = a.center_of(id);
      const Vec3 d = c - cam;
      const double r = d.norm();
      if (r < 0.3 || r > cover - 0.15 || d.x() <= 0) continue;
      // Well inside the frustum (a cell's centre one cell in from its edge).
      const double az = std::atan2(d.y(), d.x());
      if (std::abs(az) > h - 0.1 / r) continue;
      const double el = std::abs(d.z()) / std::hypot(d.x(), d.y());
      if (el > tv * std::cos(az) - 0.15 / r) continue;
      ++checked;
      ASSERT_EQ(b.raw_state_of(id), map::CellState::kFree) << "without thinning: " << c.transpose() << " from " << cam.transpose();
      ASSERT_EQ(a.raw_state_of(id), map::CellState::kFree) << "with thinning: " << c.transpose() << " from " << cam.transpose();
    }
    EXPECT_GT(checked, 500);
    // The cell of the failed plan of 2026-12-24, straight ahead.
    EXPECT_EQ(a.raw_state(cam + Vec3(0.46, 0, 0)), map::CellState::kFree);
  }
}

// --- truth ----------------------------------------------------------------------

TEST(Truth, ClippingATrunkFailsAndAClearPathPasses) {
  const World w = one_cylinder();  // trunk r = 1 at (5, 0)
  const TruthChecker truth(w, 0.2);
  // Passes at y = 1.1: centre clearance 0.1 < body radius 0.2 -> collision.
  bool clip = false;
  double min_clear = kInf;
  for (double x = 0; x < 10; x += 0.015) {
    const SegmentCheck c = truth.check_segment(Vec3(x, 1.1, 1), Vec3(x + 0.015, 1.1, 1));
    clip = clip || c.collides;
    min_clear = std::min(min_clear, c.min_clearance);
  }
  EXPECT_TRUE(clip);
  EXPECT_NEAR(min_clear, 0.1, 1e-6);
  // At y = 1.3: clearance 0.3 > 0.2 -> clear.
  clip = false;
  min_clear = kInf;
  for (double x = 0; x < 10; x += 0.015) {
    const SegmentCheck c = truth.check_segment(Vec3(x, 1.3, 1), Vec3(x + 0.015, 1.3, 1));
    clip = clip || c.collides;
    min_clear = std::min(min_clear, c.min_clearance);
  }
  EXPECT_FALSE(clip);
  EXPECT_NEAR(min_clear, 0.3, 1e-6);
  const SegmentCheck near = truth.check_segment(Vec3(5, 1.3, 1), Vec3(5, 1.3, 1));
  EXPECT_NEAR(near.closest_point.y(), 1.3, 1e-12);
  EXPECT_EQ(near.obstacle, 0);
}

TEST(Truth, ASegmentThroughAThinBoxBetweenSamplesCollides) {
  World w(Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3)));
  w.add(Box{Vec3(0, 0, 1.5), Vec3(0.05, 4, 3), 0.2});  // 5 cm wall, yawed
  const TruthChecker truth(w, 0.1);
  const Vec3 a(-0.5, 0, 1), b(0.5, 0, 1);
  // Both samples are clear of the wall...
  EXPECT_FALSE(truth.check_point(a).collides);
  EXPECT_FALSE(truth.check_point(b).collides);
  EXPECT_GT(w.distance(a), 0.1);
  EXPECT_GT(w.distance(b), 0.1);
  // ...but the swept body is not.
  const SegmentCheck c = truth.check_segment(a, b);
  EXPECT_TRUE(c.collides);
  EXPECT_EQ(c.min_clearance, 0.0);
  EXPECT_LT(std::abs(c.contact_point.x()), 0.2);
  // A step that stops 0.15 m short of the wall's face does not collide.
  EXPECT_FALSE(truth.check_segment(a, Vec3(-0.15 - 0.025 / std::cos(0.2), 0, 1)).collides);
}

TEST(Truth, ClearanceMatchesAnalyticOnRandomSegments) {
  World w(Box3(Vec3(-10, -10, 0), Vec3(10, 10, 3)));
  w.add(Cylinder{Vec2(1, 1), 0.5, 3.0});
  w.add(Box{Vec3(-1, -1, 1.5), Vec3(1, 0.5, 3), 0.7});
  const double r = 0.2;
  const TruthChecker truth(w, r);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.5, 2.5), z(0.3, 2.7), step(-0.05, 0.05);
  int agree = 0, n = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 a(u(rng), u(rng), z(rng));
    const Vec3 b = a + Vec3(step(rng), step(rng), step(rng));
    const SegmentCheck c = truth.check_segment(a, b);
    // Reference: dense sampling of the analytic signed distance.
    double ref = kInf;
    for (int i = 0; i <= 200; ++i) ref = std::min(ref, w.distance(a + (b - a) * (i / 200.0)));
    ref = std::max(ref, 0.0);
    SCOPED_TRACE(::testing::Message() << "seed 11 sample " << k);
    if (ref <= 2.0) {
      EXPECT_NEAR(c.min_clearance, ref, 1e-5);
    }
    // Away from the decision boundary the FCL verdict agrees with the analytic one.
    if (std::abs(ref - r) > 1e-3) {
      ++n;
      agree += c.collides == (ref < r);
      EXPECT_EQ(c.collides, ref < r) << "ref clearance " << ref;
    }
  }
  EXPECT_EQ(agree, n);
}

TEST(Truth, BoundsAndDroneDistances) {
  const World w = one_cylinder();
  const TruthChecker truth(w, 0.2);
  EXPECT_TRUE(truth.segment_in_bounds(Vec3(0, 0, 1), Vec3(1, 0, 1)));
  EXPECT_FALSE(truth.segment_in_bounds(Vec3(0, 0, 1), Vec3(0, 0, -0.01)));
  // Crossing segments at different times: the segments meet, the drones do not.
  const Vec3 a0(-1, 0, 1), a1(1, 0, 1), b0(0, -1, 1), b1(0, 1, 1);
  EXPECT_NEAR(segment_segment_distance(a0, a1, b0, b1), 0.0, 1e-12);
  EXPECT_NEAR(synchronous_distance(a0, a1, b0, b1), 0.0, 1e-12);  // both at the centre at s = 0.5
  EXPECT_NEAR(synchronous_distance(a0, a1, b1, b0), 0.0, 1e-12);
  const Vec3 c0(0, -1, 1), c1(0, 1, 1);
  EXPECT_NEAR(synchronous_distance(Vec3(-1, 0, 1), Vec3(0, 0, 1), c0 + Vec3(0, -1, 0), c0), 1.0, 1e-12);
  // Parallel segments 0.5 apart, overlapping.
  EXPECT_NEAR(segment_segment_distance(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0.5, 0), Vec3(3, 0.5, 0)), 0.5, 1e-12);
  // Skew segments.
  EXPECT_NEAR(segment_segment_distance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, -1, 2), Vec3(0.5, 1, 2)), 2.0, 1e-12);
  // End-point case.
  EXPECT_NEAR(segment_segment_distance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0), Vec3(4, 1, 0)), 2.0, 1e-12);
  // Law: synchronous >= segment distance, on random pairs.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 500; ++k) {
    const Vec3 p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng)), q0(u(rng), u(rng), u(rng)),
        q1(u(rng), u(rng), u(rng));
    const double ss = segment_segment_distance(p0, p1, q0, q1);
    EXPECT_LE(ss, synchronous_distance(p0, p1, q0, q1) + 1e-12);
    double brute = kInf;
    for (int i = 0; i <= 100; ++i)
      for (int j = 0; j <= 100; ++j) brute = std::min(brute, ((p0 + (p1 - p0) * (i / 100.0)) - (q0 + (q1 - q0) * (j / 100.0))).norm());
    EXPECT_LE(ss, brute + 1e-12) << "seed 5 pair " << k;
    EXPECT_GE(ss, brute - 0.03) << "seed 5 pair " << k;
  }
}
