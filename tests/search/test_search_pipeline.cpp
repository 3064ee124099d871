// Modules obstacle -> search -> assign plugged together the way the agent
// does (paper section III, Fig. 4-6): the initiator's detector finds a large
// wall, its neighbour's own map sees the wall's end, the boundary point and
// g_c follow, and ALAS places the guide points around g_c.
#include <gtest/gtest.h>

#include "vcore/agent/conversions.hpp"
#include "vcore/assign.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/obstacle.hpp"
#include "vcore/search.hpp"

using namespace vcore;
using map::CellState;

namespace {

/// Wall along x at y = 3 from x = -5 to 5; each drone saw only [seen_x0, seen_x1].
map::VoxelGrid drone_map(double seen_x0, double seen_x1) {
  map::VoxelGridConfig cfg;
  cfg.bounds = Box3(Vec3(-12, -6, 0), Vec3(12, 8, 3));
  cfg.resolution = 0.1;
  map::VoxelGrid g(cfg);
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(g.dims().prod()); ++i) {
    const Vec3 c = g.center_of(i);
    if (c.x() < seen_x0 || c.x() > seen_x1 || c.y() < -3.0) continue;
    if (std::abs(c.x()) <= 5.0 && std::abs(c.y() - 3.0) <= 0.25) {
      g.set_occupied(c);
    } else if (c.y() < 2.75 || std::abs(c.x()) > 5.0) {
      g.set_free(c);
    }
  }
  return g;
}

}  // namespace

TEST(SearchPipeline, WallEndSeenByTheNeighbourGivesTheGuidePoints) {
  // Drone 0 (at x = 0) sees the middle of the wall, drone 1 (x = 3) sees its +x end.
  const auto map0 = drone_map(-3.0, 3.0);
  const auto map1 = drone_map(1.0, 8.0);
  const Vec3 p0(0, 0, 1), p1(3, 0, 1);
  const search::PeerPositions peers = {{0, p0}, {1, p1}};

  ControlPoints q(3, 14);
  for (int i = 0; i < 14; ++i) q.col(i) = Vec3(0.0, -3.0 + i, 1.0);
  const spline::UniformBSpline core(q, 3, 1.0, 0.0);

  obstacle::LargeObstacleDetector det;
  const auto d = det.detect(map0, core, 0.0);
  ASSERT_EQ(d.status, obstacle::DetectionStatus::kLargeObstacle);
  EXPECT_TRUE(d.obstacle.partial());

  search::BoundarySearchConfig cfg;
  cfg.core_guide_distance = 1.5;
  search::BoundarySearch s0(0, cfg), s1(1, cfg);
  const search::LargeObstacleReport rep = agent::to_report(d);  // what the agent initiates with
  auto o = s0.initiate(0.0, rep, p0, peers);
  ASSERT_EQ(o.activations.size(), 1u);  // nobody on the -x side
  EXPECT_EQ(o.activations[0].receiver, 1);

  auto a = s1.on_activation(o.activations[0], 0.05);
  ASSERT_EQ(a.action.kind, search::ActionKind::kSearchLocal);
  const auto b = det.find_boundary_point(map1, a.action.endpoint, a.action.direction);
  ASSERT_TRUE(b.found);
  auto r = s1.on_local_result(0.06, agent::to_local_result(b), p1, peers);
  ASSERT_EQ(r.action.kind, search::ActionKind::kReplanCore);
  EXPECT_GT(r.action.boundary_point.x(), 5.0);
  EXPECT_GT(r.action.core_guide_point.x(), r.action.boundary_point.x());
  auto bc = s1.on_core_replanned(0.07, 3);
  ASSERT_TRUE(bc.broadcast);
  auto applied = s0.on_resolved(*bc.broadcast, 0.08);
  ASSERT_EQ(applied.action.kind, search::ActionKind::kApplyResolution);
  EXPECT_EQ(s0.state(), search::SearchState::kWaiting);

  // ALAS around g_c: a 2-drone template 1 m either side of the core.
  const Vec3 gc = applied.action.core_guide_point;
  const Vec3List templ = {gc + Vec3(-1, 0, 0), gc + Vec3(1, 0, 0)};
  assign::AlasConfig acfg;
  acfg.min_separation = 1.0;
  const auto al = assign::alas(Vec3List{p0, p1}, templ, acfg);
  EXPECT_EQ(al.assignment, (std::vector<int>{0, 1}));  // drone 0 takes the -x slot
  EXPECT_GE((al.guide_points[0] - al.guide_points[1]).norm(), 1.0 - 1e-9);
}
