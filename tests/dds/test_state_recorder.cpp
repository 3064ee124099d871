// sim::StateRecorder: the TrialRecord a DDS monitor builds from StateMsgs
// (no middleware involved). Law-based: a path through a box collides, a
// path beside it does not; two drones that swap places through each other
// collide, parallel ones do not; a lost drone is planner_error unless an
// earlier physical failure exists; series start at t = 0 at the start.
#include <gtest/gtest.h>

#include <cmath>

#include "vcore/sim/state_recorder.hpp"

namespace {

using vcore::Vec3;
using vcore::comm::StateMsg;
using vcore::sim::Failure;

const char* kYaml = R"(
name: recorder
seed: 3
time_limit: 30
world:
  bounds: {min: [-5, -10, 0], max: [30, 10, 3]}
  obstacles:
    - {type: box, center: [10, 0, 1.5], size: [1, 2, 3]}
swarm:
  start: [[0, -3, 1], [0, 3, 1]]
  goal_offset: [20, 0, 0]
  max_speed: 1.5
)";

vcore::sim::Scenario scenario() { return vcore::sim::parse_scenario(kYaml, "recorder.yaml"); }

StateMsg state(int id, double t, const Vec3& p, const Vec3& v = Vec3(1, 0, 0)) {
  StateMsg m;
  m.sender = id;
  m.time = t;
  m.state.position = p;
  m.state.velocity = v;
  return m;
}

/// Drone `id` flies a straight line from a to b over [0, T] at 20 Hz.
void fly(vcore::sim::StateRecorder& r, int id, const Vec3& a, const Vec3& b, double T) {
  for (int k = 1; k <= static_cast<int>(T * 20); ++k) {
    const double t = k / 20.0;
    r.add(state(id, t, a + (b - a) * (t / T), (b - a) / T));
  }
}

}  // namespace

TEST(StateRecorder, SeriesStartAtTheStartAndRefuseBadStates) {
  const auto sc = scenario();
  vcore::sim::StateRecorder r(sc, 0);
  EXPECT_FALSE(r.add(state(5, 1.0, Vec3(0, 0, 1))));                  // unknown drone
  EXPECT_FALSE(r.add(state(0, NAN, Vec3(0, 0, 1))));                  // non-finite time
  EXPECT_TRUE(r.add(state(0, 0.5, Vec3(0.5, -3, 1))));
  EXPECT_FALSE(r.add(state(0, 0.5, Vec3(0.6, -3, 1))));               // not after the previous
  EXPECT_FALSE(r.add(state(0, 0.6, Vec3(NAN, -3, 1))));               // non-finite position
  const auto rec = r.finish();
  ASSERT_EQ(rec.drones.size(), 2u);
  EXPECT_EQ(rec.drones[0].t.front(), 0.0);
  EXPECT_TRUE(rec.drones[0].position.front().isApprox(sc.swarm.start[0]));
  EXPECT_EQ(rec.drones[0].t.size(), 2u);
  EXPECT_EQ(rec.drones[1].t.size(), 1u);  // never heard: rests at its start
  EXPECT_EQ(rec.failure, Failure::kNone);
}

TEST(StateRecorder, PathThroughTheBoxCollidesPathBesideDoesNot) {
  const auto sc = scenario();
  for (double y : {0.0, -3.0}) {
    vcore::sim::StateRecorder r(sc, 0);
    fly(r, 0, Vec3(0, y, 1), Vec3(20, y, 1), 10.0);
    fly(r, 1, sc.swarm.start[1], sc.swarm.goals[1], 10.0);
    EXPECT_EQ(r.physical_failure(), y == 0.0) << "y = " << y;
    const auto rec = r.finish();
    if (y == 0.0) {
      EXPECT_EQ(rec.failure, Failure::kObstacleCollision);
      // the body (radius 0.2) touches the box face x = 9.5 at x = 9.3, t = 4.65 s
      EXPECT_NEAR(rec.failure_time, 4.65, 0.06);
      EXPECT_LE(rec.drones[0].t.back(), rec.failure_time + 1e-9);  // cut at the failure
    } else {
      EXPECT_EQ(rec.failure, Failure::kNone) << rec.failure_detail;
      EXPECT_NEAR(rec.min_inter_drone_distance, 6.0, 1e-6);
      const auto m = vcore::sim::compute_metrics(rec);
      EXPECT_TRUE(m.success);
      EXPECT_NEAR(m.traj_length, 20.0, 1e-6);
    }
  }
}

TEST(StateRecorder, DronesSwappingThroughEachOtherCollide) {
  const auto sc = scenario();
  vcore::sim::StateRecorder r(sc, 0);
  fly(r, 0, Vec3(2, -3, 1), Vec3(2, 3, 1), 6.0);
  fly(r, 1, Vec3(2, 3, 1), Vec3(2, -3, 1), 6.0);
  const auto rec = r.finish();
  EXPECT_EQ(rec.failure, Failure::kDroneCollision) << rec.failure_detail;
  EXPECT_NEAR(rec.failure_time, 3.0, 0.2);
  EXPECT_LT(rec.min_inter_drone_distance, 0.4);
}

TEST(StateRecorder, LostDroneIsPlannerErrorUnlessAPhysicalFailureCameFirst) {
  const auto sc = scenario();
  {
    vcore::sim::StateRecorder r(sc, 0);
    fly(r, 0, sc.swarm.start[0], sc.swarm.goals[0], 10.0);
    fly(r, 1, sc.swarm.start[1], Vec3(5, 3, 1), 2.5);
    r.mark_lost(1, 2.5);
    const auto rec = r.finish();
    EXPECT_EQ(rec.failure, Failure::kPlannerError);
    EXPECT_EQ(rec.failure_detail, "drone 1 lost");
    EXPECT_DOUBLE_EQ(rec.failure_time, 2.5);
    EXPECT_FALSE(vcore::sim::compute_metrics(rec).success);
  }
  {
    vcore::sim::StateRecorder r(sc, 0);
    fly(r, 0, Vec3(0, 0, 1), Vec3(20, 0, 1), 10.0);  // hits the box at 4.65 s
    fly(r, 1, sc.swarm.start[1], sc.swarm.goals[1], 10.0);
    r.mark_lost(1, 8.0);
    EXPECT_EQ(r.finish().failure, Failure::kObstacleCollision);
  }
}
