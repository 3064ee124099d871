// sim::append_search_events: the large-obstacle steps of an agent step as
// TrialEvents (the replay page's timeline kinds).
#include <gtest/gtest.h>

#include "vcore/sim/search_events.hpp"

namespace {

using vcore::Vec3;
using vcore::agent::StepResult;
using vcore::sim::TrialEvent;

vcore::comm::ActivationMsg activation(int sender, int initiator, const Vec3& collision) {
  vcore::comm::ActivationMsg a;
  a.sender = sender;
  a.initiator = initiator;
  a.receiver = sender + 1;
  a.collision_point = collision;
  return a;
}

vcore::comm::BoundaryResolvedMsg resolution(int sender, double at, const Vec3& p_b, const Vec3& g_c) {
  vcore::comm::BoundaryResolvedMsg b;
  b.sender = sender;
  b.boundary_point = p_b;
  b.core_guide_point = g_c;
  b.resolution_time = at;
  return b;
}

}  // namespace

TEST(SearchEvents, NothingForAPlainStep) {
  StepResult r;
  r.replanned = true;
  r.outbox.emplace_back(vcore::comm::TrajectoryMsg{});
  std::vector<TrialEvent> ev;
  vcore::sim::append_search_events(1.0, 1.0, 0, Vec3(1, 2, 3), r, ev);
  EXPECT_TRUE(ev.empty());
}

TEST(SearchEvents, DeclarationAtTheInitiatorsCollisionPoint) {
  StepResult r;
  r.large_obstacle_declared = true;
  r.outbox.emplace_back(activation(2, 2, Vec3(9, 0.5, 1)));
  std::vector<TrialEvent> ev;
  vcore::sim::append_search_events(6.2, 6.25, 2, Vec3(4, 3, 1), r, ev);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, "large_obstacle");
  EXPECT_EQ(ev[0].drone, 2);
  EXPECT_DOUBLE_EQ(ev[0].t, 6.2);
  EXPECT_TRUE(ev[0].position.isApprox(Vec3(9, 0.5, 1)));
}

TEST(SearchEvents, ForwardedActivationIsNotADeclaration) {
  StepResult r;  // drone 1 forwards drone 3's search: no declaration, no event
  r.outbox.emplace_back(activation(1, 3, Vec3(9, 0, 1)));
  std::vector<TrialEvent> ev;
  vcore::sim::append_search_events(6.3, 6.3, 1, Vec3(4, -1, 1), r, ev);
  EXPECT_TRUE(ev.empty());
  r.large_obstacle_declared = true;  // declared without an activation of its own: at the drone
  vcore::sim::append_search_events(6.3, 6.3, 1, Vec3(4, -1, 1), r, ev);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_TRUE(ev[0].position.isApprox(Vec3(4, -1, 1)));
}

TEST(SearchEvents, ResolutionGivesBoundaryPointAndCoreReplanAtGc) {
  StepResult r;
  r.core_replanned = true;
  r.outbox.emplace_back(resolution(3, 6.4, Vec3(8.8, 4.7, 1), Vec3(8.8, 8.2, 1)));
  std::vector<TrialEvent> ev;
  vcore::sim::append_search_events(6.4, 6.4, 3, Vec3(5, 3, 1), r, ev);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, "boundary_point");
  EXPECT_TRUE(ev[0].position.isApprox(Vec3(8.8, 4.7, 1)));
  EXPECT_EQ(ev[1].kind, "core_replanned");
  EXPECT_TRUE(ev[1].position.isApprox(Vec3(8.8, 8.2, 1)));
}

TEST(SearchEvents, ResentResolutionIsNotANewEvent) {
  StepResult r;  // the issuer re-sends its resolution with its core later
  r.outbox.emplace_back(resolution(3, 6.4, Vec3(8.8, 4.7, 1), Vec3(8.8, 8.2, 1)));
  std::vector<TrialEvent> ev;
  vcore::sim::append_search_events(6.9, 6.9, 3, Vec3(6, 4, 1), r, ev);
  EXPECT_TRUE(ev.empty());
}

TEST(SearchEvents, CoreReplanWithoutResolutionIsAtTheDrone) {
  StepResult r;  // e.g. nobody found the end: aim past the farthest endpoint
  r.core_replanned = true;
  std::vector<TrialEvent> ev;
  vcore::sim::append_search_events(7.0, 7.0, 0, Vec3(5, -3, 1), r, ev);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, "core_replanned");
  EXPECT_TRUE(ev[0].position.isApprox(Vec3(5, -3, 1)));
}
