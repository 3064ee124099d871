// solution_ms bookkeeping (vcore/sim/solution.hpp): what is summed, what is
// taken as the slowest, when a solution closes.
#include <gtest/gtest.h>

#include "vcore/core/error.hpp"
#include "vcore/sim/solution.hpp"

using namespace vcore;
using namespace vcore::sim;

namespace {
SolutionStep step(double t, int drone) {
  SolutionStep s;
  s.time = t;
  s.drone = drone;
  return s;
}
}  // namespace

TEST(SolutionTracker, ChainAlongTheActivationPathAndTheSlowestDroneCount) {
  SolutionTracker tr(3);
  auto s = step(1.0, 0);
  s.large_obstacle_declared = true;
  s.search_ms = 0.2;  // detection that declared
  s.activations_to = {1, 2};
  tr.add(s);
  s = step(1.01, 2);
  s.search_ms = 0.9;  // the other side's local search: no gap, parallel, off the critical path
  tr.add(s);
  s = step(1.01, 1);
  s.search_ms = 0.3;  // local search, resolved
  s.core_replanned = true;
  s.core_version = 2;
  tr.add(s);
  // Each drone: ALAS + its replan on the new core (parallel: the max counts).
  s = step(1.01, 1);
  s.search_ms = 0.05;
  s.alas_ms = 0.05;
  s.replanned_on_new_core = true;
  s.core_version = 2;
  s.plan_ms = 0.4;
  tr.add(s);
  s = step(1.02, 0);
  s.search_ms = s.alas_ms = 0.1;
  s.replanned_on_new_core = true;
  s.core_version = 2;
  s.plan_ms = 0.7;
  tr.add(s);
  EXPECT_TRUE(tr.open());  // drone 2 has not replanned yet
  s = step(1.05, 2);
  s.replanned_on_new_core = true;
  s.core_version = 1;  // still on the old core: does not count
  s.plan_ms = 5.0;
  tr.add(s);
  EXPECT_TRUE(tr.open());
  s = step(1.10, 2);
  s.search_ms = s.alas_ms = 0.02;
  s.replanned_on_new_core = true;
  s.core_version = 2;
  s.plan_ms = 0.3;
  tr.add(s);
  ASSERT_FALSE(tr.open());
  ASSERT_EQ(tr.solution_ms().size(), 1u);
  EXPECT_NEAR(tr.chain_ms()[0], 0.5, 1e-12);  // 0.2 (drone 0) + 0.3 (drone 1), not drone 2's 0.9
  EXPECT_NEAR(tr.solution_ms()[0], 0.5 + 0.8, 1e-12);  // drone 0: 0.1 + 0.7
  EXPECT_NEAR(tr.latency_s(), 0.10, 1e-12);
}

TEST(SolutionTracker, TheWallClockSumsTheSameCriticalPath) {
  // Wall times differ from CPU times (a preempted thread); the path is
  // chosen by the events, not by either clock, so both sum the same parts.
  SolutionTracker tr(2);
  auto s = step(1.0, 0);
  s.large_obstacle_declared = true;
  s.search_ms = 0.2;
  s.search_wall_ms = 2.0;
  s.activations_to = {1};
  tr.add(s);
  s = step(1.01, 1);
  s.search_ms = 0.3;
  s.search_wall_ms = 0.4;
  s.core_replanned = true;
  s.core_version = 2;
  tr.add(s);
  for (int d : {0, 1}) {
    s = step(1.02, d);
    s.search_ms = s.alas_ms = 0.1;
    s.search_wall_ms = s.alas_wall_ms = d == 0 ? 0.1 : 3.0;
    s.replanned_on_new_core = true;
    s.core_version = 2;
    s.plan_ms = d == 0 ? 0.9 : 0.5;  // CPU: drone 0 is the slowest ...
    s.plan_wall_ms = d == 0 ? 1.0 : 0.5;  // ... wall: drone 1 (3.0 + 0.5)
    tr.add(s);
  }
  ASSERT_EQ(tr.solution_ms().size(), 1u);
  ASSERT_EQ(tr.solution_wall_ms().size(), 1u);
  EXPECT_NEAR(tr.solution_ms()[0], 0.5 + 1.0, 1e-12);
  EXPECT_NEAR(tr.solution_wall_ms()[0], 2.4 + 3.5, 1e-12);
  EXPECT_NEAR(tr.chain_ms()[0], 0.5, 1e-12);
}

TEST(SolutionTracker, ASecondCoreReplanRestartsTheCondition) {
  SolutionTracker tr(2);
  auto s = step(0.0, 0);
  s.large_obstacle_declared = true;
  s.core_replanned = true;
  s.core_version = 2;
  tr.add(s);
  s = step(0.1, 0);
  s.replanned_on_new_core = true;
  s.core_version = 2;
  tr.add(s);
  s = step(0.2, 1);  // another core re-plan before drone 1 holds version 2
  s.core_replanned = true;
  s.core_version = 3;
  tr.add(s);
  s = step(0.3, 1);
  s.replanned_on_new_core = true;
  s.core_version = 3;
  tr.add(s);
  EXPECT_TRUE(tr.open()) << "drone 0 must replan on version 3 as well";
  s = step(0.4, 0);
  s.replanned_on_new_core = true;
  s.core_version = 3;
  tr.add(s);
  EXPECT_FALSE(tr.open());
  EXPECT_EQ(tr.solution_ms().size(), 1u);
}

TEST(SolutionTracker, NothingWithoutADeclarationAndBadInput) {
  SolutionTracker tr(2);
  auto s = step(0.0, 0);
  s.core_replanned = true;
  s.search_ms = 3.0;
  tr.add(s);
  s.drone = 7;  // unknown drone: ignored
  s.large_obstacle_declared = true;
  tr.add(s);
  EXPECT_FALSE(tr.open());
  EXPECT_TRUE(tr.solution_ms().empty());
  EXPECT_THROW(SolutionTracker(0), ConfigError);
}

// Both ends resolved in the same step: drones 0 and 1 publish version 2;
// CoreTrack keeps issuer 1's. A replan on issuer 0's core does not count.
TEST(SolutionTracker, SameVersionFromTwoIssuersNeedsTheWinningCore) {
  SolutionTracker tr(2);
  auto s = step(0.0, 0);
  s.large_obstacle_declared = true;
  s.core_replanned = true;
  s.replanned_on_new_core = true;
  s.core_version = 2;
  s.core_issuer = 0;
  tr.add(s);
  s = step(0.0, 1);
  s.core_replanned = true;
  s.replanned_on_new_core = true;
  s.core_version = 2;
  s.core_issuer = 1;
  tr.add(s);
  EXPECT_TRUE(tr.open());
  s = step(0.05, 0);  // drone 0 receives issuer 1's core and replans on it
  s.replanned_on_new_core = true;
  s.core_version = 2;
  s.core_issuer = 1;
  tr.add(s);
  EXPECT_FALSE(tr.open());
  EXPECT_EQ(tr.solution_ms().size(), 1u);
}

// A forwarded activation: the resolver's work starts after both hops.
TEST(SolutionTracker, ForwardedActivationsAddUp) {
  SolutionTracker tr(3);
  auto s = step(0.0, 0);
  s.large_obstacle_declared = true;
  s.search_ms = 0.1;
  s.activations_to = {1};
  tr.add(s);
  s = step(0.01, 1);
  s.search_ms = 0.2;  // no gap: forwards
  s.activations_to = {2};
  tr.add(s);
  s = step(0.02, 2);
  s.search_ms = 0.3;  // gap, core re-plan included
  s.core_replanned = true;
  s.core_version = 1;
  s.core_issuer = 2;
  tr.add(s);
  for (int d = 0; d < 3; ++d) {
    s = step(0.03, d);
    s.replanned_on_new_core = true;
    s.core_version = 1;
    s.core_issuer = 2;
    s.plan_ms = 0.05;
    tr.add(s);
  }
  ASSERT_EQ(tr.chain_ms().size(), 1u);
  EXPECT_NEAR(tr.chain_ms()[0], 0.6, 1e-12);
  EXPECT_NEAR(tr.solution_ms()[0], 0.65, 1e-12);
}
