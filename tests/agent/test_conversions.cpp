// vcore/agent/conversions.hpp: the module result types the agent glues
// together, converted in one place.
#include <gtest/gtest.h>

#include "vcore/agent/conversions.hpp"

using namespace vcore;

TEST(Conversions, ATrajectoryRoundTripsThroughItsMessageForm) {
  ControlPoints q(3, 6);
  for (int i = 0; i < 6; ++i) q.col(i) = Vec3(0.5 * i, -0.25 * i * i, 1.0 + 0.1 * i);
  const spline::UniformBSpline s(q, 3, 0.4, 12.5);
  const comm::SplineData d = agent::to_data(s);
  EXPECT_EQ(d.degree, 3);
  EXPECT_DOUBLE_EQ(d.knot_span, 0.4);
  EXPECT_DOUBLE_EQ(d.start_time, 12.5);
  const spline::UniformBSpline b = agent::from_data(d);
  EXPECT_DOUBLE_EQ(b.start_time(), s.start_time());
  EXPECT_DOUBLE_EQ(b.end_time(), s.end_time());
  for (double t = s.start_time(); t <= s.end_time(); t += 0.05)
    EXPECT_TRUE(b.position(t).isApprox(s.position(t), 1e-12)) << t;
}

TEST(Conversions, ADetectedObstacleInitiatesWithItsEndpointsAndDirection) {
  obstacle::DetectionResult d;
  d.status = obstacle::DetectionStatus::kLargeObstacle;
  d.collision_point = Vec3(9.7, 0.1, 1.0);
  d.obstacle.endpoint1 = Vec3(9.75, 3.5, 1.0);
  d.obstacle.endpoint2 = Vec3(9.75, -2.4, 1.0);
  d.obstacle.principal_direction = Vec3(0, -1, 0);
  const search::LargeObstacleReport r = agent::to_report(d);
  EXPECT_EQ(r.collision_point, d.collision_point);
  EXPECT_EQ(r.endpoint1, d.obstacle.endpoint1);
  EXPECT_EQ(r.endpoint2, d.obstacle.endpoint2);
  EXPECT_EQ(r.principal_direction, d.obstacle.principal_direction);
}

TEST(Conversions, TheLocalStepGivesAnEndpointOnlyWhenItSawTheObstacle) {
  obstacle::BoundaryPointResult b;
  b.found = true;
  b.boundary_point = Vec3(9.75, -9.4, 1.0);
  b.principal_direction = Vec3(0, -1, 0);
  b.endpoint = Vec3(9.75, -8.6, 1.0);
  b.obstacle_seen = true;
  search::LocalSearchResult r = agent::to_local_result(b);
  EXPECT_TRUE(r.found);
  EXPECT_EQ(r.boundary_point, b.boundary_point);
  EXPECT_EQ(r.principal_direction, b.principal_direction);
  EXPECT_TRUE(r.has_endpoint);
  EXPECT_EQ(r.endpoint, b.endpoint);
  b.obstacle_seen = false;  // free surroundings only
  b.found = false;
  r = agent::to_local_result(b);
  EXPECT_FALSE(r.found);
  EXPECT_FALSE(r.has_endpoint);
}
