// Large-obstacle detection (paper section III-A, Alg. 1) on the dense
// VoxelGrid: wall endpoints against the truth, rigid motions of the scene,
// trunks, partly seen walls, gaps, and the boundary search's local step.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "vcore/core/error.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/obstacle.hpp"

using namespace vcore;
using namespace vcore::obstacle;
using map::CellState;

namespace {

constexpr double kRes = 0.1;
constexpr double kPi = 3.14159265358979323846;

/// A scene in its local frame; the grid holds it moved by yaw and shift.
struct Pose {
  double yaw = 0.0;
  Vec2 shift = Vec2::Zero();
  Vec3 to_world(const Vec3& l) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return Vec3(c * l.x() - s * l.y() + shift.x(), s * l.x() + c * l.y() + shift.y(), l.z());
  }
  Vec3 to_local(const Vec3& w) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double x = w.x() - shift.x(), y = w.y() - shift.y();
    return Vec3(c * x + s * y, -s * x + c * y, w.z());
  }
  Vec3 dir_world(const Vec3& l) const { return to_world(l) - to_world(Vec3::Zero()); }
};
std::ostream& operator<<(std::ostream& os, const Pose& p) {
  return os << "yaw=" << p.yaw << " shift=(" << p.shift.transpose() << ")";
}

using Classifier = std::function<CellState(const Vec3& local)>;

map::VoxelGrid make_grid(const Pose& pose, const Classifier& cls) {
  map::VoxelGridConfig cfg;
  cfg.bounds = Box3(Vec3(-16, -16, 0), Vec3(16, 16, 3));
  cfg.resolution = kRes;
  map::VoxelGrid g(cfg);
  const Eigen::Vector3i d = g.dims();
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(d.prod()); ++i) {
    const Vec3 c = g.center_of(i);
    const CellState s = cls(pose.to_local(c));
    if (s == CellState::kOccupied) g.set_occupied(c);
    if (s == CellState::kFree) g.set_free(c);
  }
  return g;
}

/// A wall along local x at y = 3 (0.5 m thick, 3 m high) from x0 to x1.
/// Seen: the free space in front of it over [seen_x0, seen_x1] (y in [-3, 2.75]),
/// and the wall cells inside that x range; the rest is unknown.
Classifier wall(double x0, double x1, double seen_x0, double seen_x1) {
  return [=](const Vec3& l) {
    const bool in_x = l.x() >= x0 && l.x() <= x1;
    const bool seen = l.x() >= seen_x0 && l.x() <= seen_x1;
    if (!seen) return CellState::kUnknown;
    if (in_x && std::abs(l.y() - 3.0) <= 0.25) return CellState::kOccupied;
    if (l.y() < 2.75 && l.y() > -3.0) return CellState::kFree;
    return CellState::kUnknown;
  };
}

/// The core: a straight line through local (0, -2, 1) -> (0, 8, 1), 1 m/s.
spline::UniformBSpline core_line(const Pose& pose) {
  const int n = 14;
  ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = pose.to_world(Vec3(0.0, -3.0 + i * 1.0, 1.0));
  return spline::UniformBSpline(q, 3, 1.0, 0.0);  // domain t in [0, 11]: y from -2 to 9
}

double nearest(const Vec3& a, const Vec3& t1, const Vec3& t2) { return std::min((a - t1).norm(), (a - t2).norm()); }

}  // namespace

TEST(Detector, WallOfKnownWidthGivesEndpointsWithinOneCell) {
  const Pose pose;
  // A 10 m wall; the ground beyond its ends is not seen yet.
  const auto g = make_grid(pose, wall(-5.0, 5.0, -5.0, 5.0));
  LargeObstacleDetector det;
  const DetectionResult r = det.detect(g, core_line(pose), 0.0);
  ASSERT_EQ(r.status, DetectionStatus::kLargeObstacle) << r.obstacle.verdict;
  EXPECT_EQ(r.obstacle.verdict, ObstacleVerdict::kLarge);
  EXPECT_LE((r.obstacle.endpoint1 - Vec3(5.0, 3.0, 1.0)).norm(), kRes + 1e-9) << r.obstacle.endpoint1.transpose();
  EXPECT_LE((r.obstacle.endpoint2 - Vec3(-5.0, 3.0, 1.0)).norm(), kRes + 1e-9) << r.obstacle.endpoint2.transpose();
  EXPECT_NEAR(std::abs(r.obstacle.principal_direction.x()), 1.0, 1e-6);
  EXPECT_NEAR(r.obstacle.extent, 10.0, 2 * kRes);
  // The collision point is where the core first enters the wall.
  EXPECT_NEAR(r.collision_point.x(), 0.0, 1e-9);
  EXPECT_GE(r.collision_point.y(), 2.7 - 1e-9);  // the wall's cells start at y = 2.7
  EXPECT_LE(r.collision_point.y(), 2.75 + 0.1 + kRes);
  EXPECT_GT(r.obstacle.frontier_count, 0);
  EXPECT_LT(r.obstacle.frontier_count, r.obstacle.region_cells + 1);
  EXPECT_FALSE(r.obstacle.free_neighbors1 || r.obstacle.free_neighbors2);
  // Nothing is known beyond either end: both ends flagged unknown.
  EXPECT_TRUE(r.obstacle.end1_unknown && r.obstacle.end2_unknown);
  EXPECT_FALSE(r.obstacle.truncated);
}

TEST(Detector, ShortWallBelowDeltaIsNotLarge) {
  const Pose pose;
  const auto g = make_grid(pose, wall(-1.5, 1.5, -1.5, 1.5));  // 3 m < delta = 4 m
  LargeObstacleDetector det;
  const DetectionResult r = det.detect(g, core_line(pose), 0.0);
  EXPECT_EQ(r.status, DetectionStatus::kPassable);
  EXPECT_EQ(r.obstacle.verdict, ObstacleVerdict::kSmall);
  EXPECT_EQ(r.obstacles_skipped, 1);
}

struct PoseCase {
  double yaw_deg;
  double sx, sy;
};
std::ostream& operator<<(std::ostream& os, const PoseCase& c) {
  return os << "yaw_deg=" << c.yaw_deg << " shift=(" << c.sx << ", " << c.sy << ")";
}
class DetectorRigidMotion : public ::testing::TestWithParam<PoseCase> {};

TEST_P(DetectorRigidMotion, ResultMovesWithTheScene) {
  const PoseCase c = GetParam();
  const Pose pose{c.yaw_deg * kPi / 180.0, Vec2(c.sx, c.sy)};
  const auto g = make_grid(pose, wall(-5.0, 5.0, -5.0, 5.0));
  LargeObstacleDetector det;
  const DetectionResult r = det.detect(g, core_line(pose), 0.0);
  ASSERT_EQ(r.status, DetectionStatus::kLargeObstacle) << pose;
  const Vec3 t1 = pose.to_world(Vec3(5.0, 3.0, 1.0)), t2 = pose.to_world(Vec3(-5.0, 3.0, 1.0));
  // Rotated walls are rasterized: allow two cells.
  const double tol = std::fmod(c.yaw_deg, 90.0) == 0.0 ? kRes + 1e-9 : 2.0 * kRes;
  EXPECT_LE(nearest(r.obstacle.endpoint1, t1, t2), tol) << pose << " e1=" << r.obstacle.endpoint1.transpose();
  EXPECT_LE(nearest(r.obstacle.endpoint2, t1, t2), tol) << pose << " e2=" << r.obstacle.endpoint2.transpose();
  EXPECT_GT((r.obstacle.endpoint1 - r.obstacle.endpoint2).norm(), 9.0);
  const Vec3 d_true = pose.dir_world(Vec3::UnitX());
  EXPECT_GT(std::abs(r.obstacle.principal_direction.dot(d_true)), std::cos(2.0 * kPi / 180.0)) << pose;
  EXPECT_DOUBLE_EQ(r.obstacle.principal_direction.z(), 0.0);
  const Vec3 hit_local = pose.to_local(r.collision_point);
  EXPECT_NEAR(hit_local.x(), 0.0, 1e-6) << pose;
  EXPECT_NEAR(hit_local.y(), 2.8, 1.5 * kRes) << pose;
}

INSTANTIATE_TEST_SUITE_P(Poses, DetectorRigidMotion,
                         ::testing::Values(PoseCase{0, 0, 0}, PoseCase{0, 1.3, -0.7}, PoseCase{90, 0, 0},
                                           PoseCase{180, -2.0, 1.0}, PoseCase{30, 0.37, 0.11},
                                           PoseCase{-45, -1.0, 2.0}, PoseCase{63, 0.5, -0.5}));

TEST(Detector, TrunkIsNotLarge) {
  const Pose pose;
  // A trunk of radius 0.3 m at (0, 3): seen all around.
  auto trunk = [](bool surroundings_known) {
    return [=](const Vec3& l) {
      if (std::hypot(l.x(), l.y() - 3.0) <= 0.3) return CellState::kOccupied;
      if (surroundings_known) return CellState::kFree;
      return l.y() < 3.0 ? CellState::kFree : CellState::kUnknown;  // only its front seen
    };
  };
  LargeObstacleDetector det;
  const DetectionResult a = det.detect(make_grid(pose, trunk(true)), core_line(pose), 0.0);
  EXPECT_EQ(a.status, DetectionStatus::kPassable);
  EXPECT_EQ(a.obstacle.verdict, ObstacleVerdict::kFreeNeighbors);
  EXPECT_LT(a.obstacle.extent, 1.0);
  const DetectionResult b = det.detect(make_grid(pose, trunk(false)), core_line(pose), 0.0);
  EXPECT_EQ(b.status, DetectionStatus::kPassable);
  EXPECT_NE(b.obstacle.verdict, ObstacleVerdict::kLarge);
  EXPECT_LT(b.obstacle.extent, 1.0);
}

TEST(Detector, WallSeenOnlyInPart) {
  const Pose pose;
  LargeObstacleDetector det;
  // The wall really spans [-5, 5] but only x <= 2 has been seen; the ground
  // beyond its -x end is seen and free.
  {
    const auto g = make_grid(pose, [](const Vec3& l) {
      if (l.x() > 2.0) return CellState::kUnknown;
      if (l.x() >= -5.0 && std::abs(l.y() - 3.0) <= 0.25) return CellState::kOccupied;
      if (l.x() > -9.0 && l.y() > -3.0 && (l.y() < 2.75 || l.x() < -5.0)) return CellState::kFree;
      return CellState::kUnknown;
    });
    const DetectionResult r = det.detect(g, core_line(pose), 0.0);
    // Endpoints at the known extent; the unknown end flagged; the free end
    // has free neighbours, but 5 m from the collision point, beyond
    // free_neighbor_reach (delta / 2): the 7 m known extent makes it large.
    EXPECT_EQ(r.status, DetectionStatus::kLargeObstacle);
    EXPECT_EQ(r.obstacle.verdict, ObstacleVerdict::kLarge);
    EXPECT_LE((r.obstacle.endpoint1 - Vec3(2.0, 3.0, 1.0)).norm(), kRes + 1e-9) << r.obstacle.endpoint1.transpose();
    EXPECT_LE((r.obstacle.endpoint2 - Vec3(-5.0, 3.0, 1.0)).norm(), kRes + 1e-9);
    EXPECT_TRUE(r.obstacle.end1_unknown);
    EXPECT_FALSE(r.obstacle.end2_unknown);
    EXPECT_TRUE(r.obstacle.partial());
    EXPECT_TRUE(r.obstacle.free_neighbors2);
    EXPECT_FALSE(r.obstacle.free_neighbors1);
    EXPECT_LT(r.obstacle.free_center2.x(), -5.0);
  }
  // Only [-3, 2] seen: large at the known extent (5 m > 4 m), both ends partial.
  {
    const auto g = make_grid(pose, wall(-5.0, 5.0, -3.0, 2.0));
    const DetectionResult r = det.detect(g, core_line(pose), 0.0);
    ASSERT_EQ(r.status, DetectionStatus::kLargeObstacle);
    EXPECT_LE(nearest(r.obstacle.endpoint1, Vec3(2, 3, 1), Vec3(-3, 3, 1)), kRes + 1e-9);
    EXPECT_LE(nearest(r.obstacle.endpoint2, Vec3(2, 3, 1), Vec3(-3, 3, 1)), kRes + 1e-9);
    EXPECT_TRUE(r.obstacle.partial());
  }
}

TEST(Detector, GapInAWallCountsAsFreeNeighbours) {
  const Pose pose;
  // A 40 m wall (longer than the flood-fill radius) with a 1 m gap at x in [0.5, 1.5].
  auto long_wall = [](bool gap) {
    return [=](const Vec3& l) {
      const bool in_gap = gap && l.x() > 0.5 && l.x() < 1.5;
      if (std::abs(l.y() - 3.0) <= 0.25) return in_gap ? CellState::kFree : CellState::kOccupied;
      if (l.y() < 2.75 && l.y() > -3.0) return CellState::kFree;
      return in_gap && l.y() < 6.0 ? CellState::kFree : CellState::kUnknown;
    };
  };
  LargeObstacleDetector det;
  const DetectionResult with_gap = det.detect(make_grid(pose, long_wall(true)), core_line(pose), 0.0);
  EXPECT_EQ(with_gap.status, DetectionStatus::kPassable);
  EXPECT_EQ(with_gap.obstacle.verdict, ObstacleVerdict::kFreeNeighbors);
  EXPECT_TRUE(with_gap.obstacle.free_neighbors1);
  EXPECT_FALSE(with_gap.obstacle.free_neighbors2);
  EXPECT_TRUE(with_gap.obstacle.truncated);  // the -x side runs past the radius
  EXPECT_NEAR(with_gap.obstacle.free_center1.x(), 0.5 + 0.25, 0.15);  // the slab (0.5 m deep) inside the gap
  const DetectionResult no_gap = det.detect(make_grid(pose, long_wall(false)), core_line(pose), 0.0);
  EXPECT_EQ(no_gap.status, DetectionStatus::kLargeObstacle);
  EXPECT_TRUE(no_gap.obstacle.truncated);
  EXPECT_NEAR(no_gap.obstacle.extent, 2 * det.config().region_radius, 0.5);
}

TEST(Detector, ClearCoreAndJumpOverPassableObstacles) {
  const Pose pose;
  LargeObstacleDetector det;
  const auto empty = make_grid(pose, [](const Vec3&) { return CellState::kFree; });
  const DetectionResult c = det.detect(empty, core_line(pose), 0.0);
  EXPECT_EQ(c.status, DetectionStatus::kClear);
  EXPECT_NEAR(c.checked_length, 11.0, 0.05);
  EXPECT_GE(c.samples, 100);  // Delta s = 0.1 m over 11 m
  // Two trunks in a row, then a large wall behind them: the walk jumps both.
  const auto g = make_grid(pose, [](const Vec3& l) {
    if (std::hypot(l.x(), l.y() - 0.0) <= 0.3 || std::hypot(l.x(), l.y() - 2.0) <= 0.3) return CellState::kOccupied;
    if (std::abs(l.x()) <= 6.0 && std::abs(l.y() - 6.0) <= 0.25) return CellState::kOccupied;
    if (std::abs(l.x()) <= 6.0 && l.y() < 5.75) return CellState::kFree;
    return CellState::kUnknown;
  });
  const DetectionResult r = det.detect(g, core_line(pose), 0.0);
  ASSERT_EQ(r.status, DetectionStatus::kLargeObstacle);
  EXPECT_EQ(r.obstacles_skipped, 2);
  EXPECT_NEAR(r.collision_point.y(), 5.8, 0.11);
  // Time as argument: from t = 5 (y = 3) both trunks are behind the walk.
  const DetectionResult later = det.detect(g, core_line(pose), 5.0);
  EXPECT_EQ(later.status, DetectionStatus::kLargeObstacle);
  EXPECT_EQ(later.obstacles_skipped, 0);
  // A horizon shorter than the distance to the wall sees only the trunks.
  DetectorConfig cfg;
  cfg.horizon = 5.0;
  LargeObstacleDetector near_det(cfg);
  EXPECT_EQ(near_det.detect(g, core_line(pose), 0.0).status, DetectionStatus::kPassable);
}

TEST(Detector, BoundaryPointNearTheEndpoint) {
  const Pose pose;
  LargeObstacleDetector det;
  // The drone sees the +x end of the wall (x = 5) and free ground beyond it.
  const auto g = make_grid(pose, [](const Vec3& l) {
    if (l.x() < 2.0) return CellState::kUnknown;
    if (l.x() <= 5.0 && std::abs(l.y() - 3.0) <= 0.25) return CellState::kOccupied;
    if (l.x() < 9.0 && l.y() > -3.0 && (l.y() < 2.75 || l.x() > 5.0)) return CellState::kFree;
    return CellState::kUnknown;
  });
  // The initiator's endpoint was at its known extent x = 4 (the wall goes on to 5).
  const BoundaryPointResult b = det.find_boundary_point(g, Vec3(4.0, 3.0, 1.0), Vec3(1, 0, 0));
  ASSERT_TRUE(b.found);
  EXPECT_TRUE(b.obstacle_seen);
  EXPECT_GT(b.boundary_point.x(), 5.0);
  EXPECT_LT(b.boundary_point.x(), 5.6);
  EXPECT_NEAR(b.boundary_point.y(), 3.0, 0.2);
  EXPECT_GT(b.principal_direction.x(), 0.99);  // oriented along the search direction
  EXPECT_LE((b.endpoint - Vec3(5.0, 3.0, 1.0)).norm(), kRes + 1e-9);
  // Searching towards -x in this map: the wall's -x end is unknown, nothing found,
  // the own endpoint (known extent, x = 2) is reported for forwarding.
  const BoundaryPointResult m = det.find_boundary_point(g, Vec3(2.5, 3.0, 1.0), Vec3(-1, 0, 0));
  EXPECT_FALSE(m.found);
  EXPECT_TRUE(m.obstacle_seen);
  EXPECT_LT(m.principal_direction.x(), -0.99);
  EXPECT_NEAR(m.endpoint.x(), 2.0, kRes + 1e-9);
  // An endpoint in the own map's free space: its surroundings are the free neighbours.
  const BoundaryPointResult f = det.find_boundary_point(g, Vec3(7.5, 1.0, 1.0), Vec3(1, 0, 0));
  EXPECT_TRUE(f.found);
  EXPECT_FALSE(f.obstacle_seen);
  EXPECT_LT((f.boundary_point - Vec3(7.5, 1.0, 1.0)).head<2>().norm(), 0.2);
  // Unknown surroundings: nothing.
  EXPECT_FALSE(det.find_boundary_point(g, Vec3(-8.0, 1.0, 1.0), Vec3(1, 0, 0)).found);
}

TEST(Detector, InvalidInputAndConfig) {
  LargeObstacleDetector det;
  const auto g = make_grid(Pose{}, [](const Vec3&) { return CellState::kFree; });
  EXPECT_EQ(det.detect(g, spline::UniformBSpline(), 0.0).status, DetectionStatus::kInvalidInput);
  EXPECT_EQ(det.detect(g, core_line(Pose{}), std::nan("")).status, DetectionStatus::kInvalidInput);
  DetectorConfig cfg;
  cfg.step = -1.0;
  try {
    LargeObstacleDetector bad(cfg);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "DetectorConfig.step");
  }
  EXPECT_STREQ(to_string(DetectionStatus::kLargeObstacle), "large_obstacle");
  EXPECT_STREQ(to_string(ObstacleVerdict::kFreeNeighbors), "free_neighbors");
}

// Regression: a wall wider than delta whose both ends the drone can see past
// (free space beyond each end) must still be large: free neighbours count
// only "around the collision point" (Fig. 4a), within free_neighbor_reach.
/// A wall along local x at y = 3 from x0 to x1, everything else seen free.
Classifier open_wall(double x0, double x1) {
  return [=](const Vec3& l) {
    if (l.x() >= x0 && l.x() <= x1 && std::abs(l.y() - 3.0) <= 0.25) return CellState::kOccupied;
    return CellState::kFree;
  };
}

TEST(Detector, WallSeenPastBothEndsIsStillLarge) {
  const Pose pose;
  const auto g = make_grid(pose, open_wall(-5.0, 5.0));
  LargeObstacleDetector det;
  const DetectionResult r = det.detect(g, core_line(pose), 0.0);
  EXPECT_EQ(r.status, DetectionStatus::kLargeObstacle);
  EXPECT_TRUE(r.obstacle.free_neighbors1 && r.obstacle.free_neighbors2) << "both ends are seen free";
  EXPECT_NEAR(r.obstacle.extent, 10.0, 2 * kRes);
}

TEST(Detector, WallEndingNearTheCollisionPointIsPassable) {
  const Pose pose;
  // End at x = 1.5 (within delta / 2 = 2 m of the core at x = 0), free beyond it.
  const auto g = make_grid(pose, open_wall(-8.5, 1.5));
  LargeObstacleDetector det;
  const DetectionResult r = det.detect(g, core_line(pose), 0.0);
  EXPECT_EQ(r.status, DetectionStatus::kPassable);
  EXPECT_EQ(r.obstacle.verdict, ObstacleVerdict::kFreeNeighbors);
}

TEST(Detector, MinFreeFractionRejectsAMostlyUnknownEnd) {
  const Pose pose;
  // A wall on x in [-5, 2] whose +x end is barely seen: beyond it only a
  // thin line of free cells (grazing rays) in otherwise unknown space.
  const auto g = make_grid(pose, [](const Vec3& l) {
    if (l.x() >= -5.0 && l.x() <= 2.0 && std::abs(l.y() - 3.0) <= 0.25) return CellState::kOccupied;
    if (l.x() > 2.0) return std::abs(l.y() - 2.8) < 0.05 ? CellState::kFree : CellState::kUnknown;
    if (l.y() < 2.75 && l.y() > -3.0) return CellState::kFree;
    return CellState::kUnknown;
  });
  LargeObstacleDetector loose;  // default: a few free cells are enough
  const ObstacleAnalysis a = loose.analyze(g, pose.to_world(Vec3(0.0, 3.0, 1.0)));
  EXPECT_TRUE(a.free_neighbors1);
  DetectorConfig c;
  c.min_free_fraction = 0.5;
  LargeObstacleDetector strict(c);
  const ObstacleAnalysis b = strict.analyze(g, pose.to_world(Vec3(0.0, 3.0, 1.0)));
  EXPECT_FALSE(b.free_neighbors1);
  EXPECT_NEAR(b.extent, a.extent, 1e-12);
  c.min_free_fraction = 1.5;
  EXPECT_THROW(LargeObstacleDetector{c}, ConfigError);
}

TEST(Detector, ReserveChangesNothingButTheBuffers) {
  const Pose pose;
  const auto g = make_grid(pose, wall(-5.0, 5.0, -6.0, 6.0));
  LargeObstacleDetector cold, warm;
  warm.reserve(g);
  warm.reserve(g);  // idempotent
  const DetectionResult a = cold.detect(g, core_line(pose), 0.0);
  const DetectionResult b = warm.detect(g, core_line(pose), 0.0);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ((a.obstacle.endpoint1 - b.obstacle.endpoint1).norm(), 0.0);
  EXPECT_EQ((a.obstacle.endpoint2 - b.obstacle.endpoint2).norm(), 0.0);
  EXPECT_EQ(a.obstacle.frontier_count, b.obstacle.frontier_count);
}
