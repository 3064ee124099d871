// The agent's step API: validation, message handling, and a closed-loop
// flight of a small swarm in open space through the in-process message path.
#include <gtest/gtest.h>

#include <cmath>

#include "vcore/agent/agent.hpp"
#include "vcore/agent/conversions.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "../opt/forest.hpp"
#include "agent_fixtures.hpp"

using namespace vcore;
using agent::Agent;
using agent::AgentConfig;
using agent::FormationMode;

namespace {

using test::free_map;
using test::line_config;

comm::SplineData line_spline(double t0) {
  comm::SplineData d;
  d.degree = 3;
  d.knot_span = 0.5;
  d.start_time = t0;
  d.control_points = ControlPoints::Zero(3, 6);
  for (int i = 0; i < 6; ++i) d.control_points.col(i) = Vec3(i, 0, 1);
  return d;
}

}  // namespace

TEST(AgentConfig, RefusesBadFieldsByName) {
  const auto m = free_map();
  auto expect_field = [&](AgentConfig c, const std::string& field) {
    try {
      Agent a(c, 0, m);
      FAIL() << "accepted bad " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  AgentConfig c = line_config(2, FormationMode::kVirtualCore);
  auto bad = c;
  bad.max_speed = 0;
  expect_field(bad, "AgentConfig.max_speed");
  bad = c;
  bad.max_acc = -1;
  expect_field(bad, "AgentConfig.max_acc");
  bad = c;
  bad.core.speed = std::nan("");
  expect_field(bad, "AgentConfig.core.speed");
  bad = c;
  bad.planner.lambda_c = -1;
  expect_field(bad, "AgentConfig.planner.lambda_c");
  bad = c;
  bad.planner.time_budget_ms = 0;
  expect_field(bad, "AgentConfig.planner.time_budget_ms");
  bad = c;
  bad.allocation.check_horizon = 0;
  expect_field(bad, "AgentConfig.allocation.check_horizon");
  bad = c;
  bad.detector.large_threshold = std::nan("");
  expect_field(bad, "AgentConfig.detector.large_threshold");
  bad = c;
  bad.planner.creep.speed = 0;  // a nested module field keeps its whole path
  expect_field(bad, "AgentConfig.planner.creep.speed");
  bad = c;
  bad.planner.astar.resolution = 0;  // a config of its own inside the planner's
  expect_field(bad, "AgentConfig.planner.AStarConfig.resolution");
  bad = c;
  bad.radius_margin = 0;  // R would equal xi_max
  expect_field(bad, "AgentConfig.radius_margin");
  bad = c;
  bad.goals.pop_back();
  expect_field(bad, "AgentConfig.goals");
  bad = c;
  bad.starts[1](2) = std::nan("");
  expect_field(bad, "AgentConfig.starts[1]");
  bad = c;
  bad.plan_budget_growth_max = 0.5;
  expect_field(bad, "AgentConfig.plan_budget_growth_max");
  bad = c;
  bad.rebroadcast_period = 0;
  expect_field(bad, "AgentConfig.rebroadcast_period");
  bad = c;
  bad.neighbour_lost_age = c.neighbour_stale_age;
  expect_field(bad, "AgentConfig.neighbour_lost_age");
  bad = c;
  bad.stale_growth = -1;
  expect_field(bad, "AgentConfig.stale_growth");
  bad = c;
  bad.detour_avoid_radius = -0.1;
  expect_field(bad, "AgentConfig.detour_avoid_radius");
  bad = c;
  bad.detour_avoid_lifetime = 0;
  expect_field(bad, "AgentConfig.detour_avoid_lifetime");
  bad = c;
  bad.policy.detection_period = 0;
  expect_field(bad, "AgentPolicy.detection_period");
  bad = c;
  bad.policy.escape_after = 0;
  expect_field(bad, "AgentPolicy.escape_after");
  bad = c;
  bad.policy.alas_scale_max = std::nan("");
  expect_field(bad, "AgentPolicy.alas_scale_max");
  bad = c;
  bad.policy.local_search_timeout = 2 * c.policy.search_lifetime;
  expect_field(bad, "AgentPolicy.local_search_timeout");
  // Every field of the table refuses a non-finite value under its own name.
  for (const vcore::agent::PolicyField& f : vcore::agent::policy_fields()) {
    bad = c;
    if (f.real) bad.policy.*(f.real) = std::nan("");
    else bad.policy.*(f.count) = -1;
    expect_field(bad, std::string("AgentPolicy.") + f.name);
  }
  bad = c;
  bad.creep_replan_period = c.replan_period + 0.1;
  expect_field(bad, "AgentConfig.creep_replan_period");
  bad = c;
  bad.sighting_max_age = 0;
  expect_field(bad, "AgentConfig.sighting_max_age");
  bad = c;
  bad.sighting_margin = -1;
  expect_field(bad, "AgentConfig.sighting_margin");
  EXPECT_THROW(Agent(c, 2, m), ConfigError);  // id out of range
}

TEST(AgentMessages, RefusesInvalidAndStale) {
  const auto m = free_map();
  AgentConfig c = line_config(3, FormationMode::kVirtualCore);
  Agent a(c, 1, m);
  // Unknown sender.
  a.on_message(comm::TrajectoryMsg{7, 1, line_spline(0)}, 0.0);
  // Non-finite control point.
  auto nan_spline = line_spline(0);
  nan_spline.control_points(1, 2) = std::nan("");
  a.on_message(comm::TrajectoryMsg{0, 1, nan_spline}, 0.0);
  // Sizes that do not fit: a cubic with 3 control points, a zero knot span.
  auto short_spline = line_spline(0);
  short_spline.control_points = ControlPoints::Zero(3, 3);
  a.on_message(comm::TrajectoryMsg{0, 1, short_spline}, 0.0);
  auto zero_span = line_spline(0);
  zero_span.knot_span = 0.0;
  a.on_message(comm::CoreTrajectoryMsg{0, 9, zero_span}, 0.0);
  EXPECT_EQ(a.stats().messages_refused, 4u);
  EXPECT_EQ(a.stats().messages_accepted, 0u);
  EXPECT_EQ(a.core(), nullptr) << "a refused core was applied";
  // A core arrives (version 3), then a stale version 2 and a duplicate: refused.
  a.on_message(comm::CoreTrajectoryMsg{0, 3, line_spline(0)}, 0.0);
  ASSERT_NE(a.core(), nullptr);
  EXPECT_EQ(a.core_version(), 3u);
  auto other = line_spline(0);
  other.control_points.row(1).setConstant(5.0);
  a.on_message(comm::CoreTrajectoryMsg{2, 2, other}, 0.1);
  a.on_message(comm::CoreTrajectoryMsg{0, 3, other}, 0.2);
  EXPECT_EQ(a.core_version(), 3u);
  EXPECT_NEAR(a.core()->position(1.0).y(), 0.0, 1e-12) << "a stale core rolled the core back";
  EXPECT_EQ(a.stats().core_updates_refused, 2u);
  // A newer version replaces it.
  a.on_message(comm::CoreTrajectoryMsg{2, 4, other}, 0.3);
  EXPECT_EQ(a.core_version(), 4u);
  EXPECT_NEAR(a.core()->position(1.0).y(), 5.0, 1e-12);
}

TEST(AgentMessages, FollowerWaitsForCore) {
  const auto m = free_map();
  AgentConfig c = line_config(2, FormationMode::kVirtualCore);
  Agent follower(c, 1, m);
  follower.on_odometry(State{c.starts[1], Vec3::Zero(), Vec3::Zero()}, 0.0);
  EXPECT_EQ(follower.step(0.0).status, agent::AgentStatus::kWaitingForCore);
  Agent leader(c, 0, m);
  leader.on_odometry(State{c.starts[0], Vec3::Zero(), Vec3::Zero()}, 0.0);
  const auto r = leader.step(0.0);
  bool sent_core = false;
  for (const auto& msg : r.outbox) {
    if (std::holds_alternative<comm::CoreTrajectoryMsg>(msg)) sent_core = true;
    follower.on_message(msg, 0.0);
  }
  EXPECT_TRUE(sent_core);
  ASSERT_NE(follower.core(), nullptr);
  EXPECT_NE(follower.step(0.01).status, agent::AgentStatus::kWaitingForCore);
}

class AgentFlight : public ::testing::TestWithParam<FormationMode> {};

TEST_P(AgentFlight, SwarmReachesGoalsInOpenSpace) {
  const FormationMode mode = GetParam();
  const int n = 3;
  const auto m = free_map();
  AgentConfig c = line_config(n, mode);
  std::vector<Agent> agents;
  for (int i = 0; i < n; ++i) agents.emplace_back(c, i, m);
  std::vector<State> st(n);
  std::vector<std::optional<spline::UniformBSpline>> exec(n);
  for (int i = 0; i < n; ++i) st[i].position = c.starts[i];
  std::vector<comm::Message> wire;
  const double dt = 0.02;
  double t = 0;
  double min_pair = 1e9;
  for (; t < 40.0; t += dt) {
    std::vector<comm::Message> next_wire;
    for (int i = 0; i < n; ++i) {
      for (const auto& msg : wire) agents[i].on_message(msg, t);  // own messages are ignored
      agents[i].on_odometry(st[i], t);
      auto r = agents[i].step(t);
      if (r.trajectory) exec[i] = *r.trajectory;
      for (auto& msg : r.outbox) next_wire.push_back(std::move(msg));
    }
    wire = std::move(next_wire);
    bool all = true;
    for (int i = 0; i < n; ++i) {
      if (exec[i]) {
        const double te = std::min(t + dt, exec[i]->end_time());
        st[i] = State{exec[i]->position(te), t + dt < exec[i]->end_time() ? exec[i]->velocity(te) : Vec3::Zero(),
                      Vec3::Zero()};
      }
      all = all && (st[i].position - c.goals[i]).norm() < 0.5;
    }
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) min_pair = std::min(min_pair, (st[i].position - st[j].position).norm());
    if (all) break;
  }
  for (int i = 0; i < n; ++i)
    EXPECT_LT((st[i].position - c.goals[i]).norm(), 0.5) << "drone " << i << " mode " << to_string(mode);
  EXPECT_GT(min_pair, 0.4);
  EXPECT_LT(t, 40.0);
}

INSTANTIATE_TEST_SUITE_P(Modes, AgentFlight,
                         ::testing::Values(FormationMode::kVirtualCore, FormationMode::kNone,
                                           FormationMode::kLaplacian),
                         [](const auto& p) { return std::string(to_string(p.param)); });

namespace {

/// A cup open toward the start: a wall across the line at x = 6 for
/// |y| <= 4 and side walls along y = +-4 from x = 3 to 6, floor to ceiling;
/// fully known. The straight line, the local horizon (7.5 m) and the local
/// planner's A* box (3 m round start and local goal) all end inside it.
map::VoxelGrid cup_map() {
  map::VoxelGrid m = test::test_grid(Box3(Vec3(-3, -9, 0), Vec3(16, 9, 3)), map::CellState::kFree);
  for (double z = 0.05; z < 3.0; z += 0.1) {
    for (double y = -4.0; y <= 4.0; y += 0.05) m.set_occupied(Vec3(6.0, y, z));
    for (double x = 3.0; x <= 6.0; x += 0.05) {
      m.set_occupied(Vec3(x, -4.0, z));
      m.set_occupied(Vec3(x, 4.0, z));
    }
  }
  return m;
}

/// Flies one agent with perfect tracking from `start` for up to `limit` s
/// (steps of 20 ms); `done(t, state)` after every step ends the flight
/// early by returning true. Returns whether it did.
template <class Done>
bool fly_one(Agent& a, const Vec3& start, double limit, Done&& done) {
  State st;
  st.position = start;
  std::optional<spline::UniformBSpline> exec;
  const double dt = 0.02;
  for (double t = 0; t < limit; t += dt) {
    a.on_odometry(st, t);
    auto r = a.step(t);
    if (r.trajectory) exec = *r.trajectory;
    if (exec) {
      const double te = std::min(t + dt, exec->end_time());
      st = State{exec->position(te), t + dt < exec->end_time() ? exec->velocity(te) : Vec3::Zero(), Vec3::Zero()};
    }
    if (done(t, st)) return true;
  }
  return false;
}

/// One drone flies from (0, 0, 1) to (12, 0, 1), perfect tracking; returns
/// whether it arrived within `limit` s, and the agent's stats.
std::pair<bool, agent::AgentStats> fly_cup(double progress_timeout, double limit, int detour_after_failures = 2) {
  const auto m = cup_map();
  AgentConfig c = line_config(1, FormationMode::kNone);
  c.starts = {Vec3(0, 0, 1)};
  c.goals = {Vec3(12, 0, 1)};
  c.progress_timeout = progress_timeout;
  c.policy.detour_after_failures = detour_after_failures;
  // The mechanism, not the speed: budgets a sanitizer build also meets
  // (its A* is several times slower; the 20 ms default ran out there).
  c.detour_budget_ms = 500.0;
  c.planner.time_budget_ms = 50.0;
  Agent a(c, 0, m);
  const bool arrived = fly_one(a, c.starts[0], limit, [&](double t, const State& st) {
    EXPECT_FALSE(m.raw_state(st.position) == map::CellState::kOccupied) << "t " << t << " in the wall";
    return (st.position - c.goals[0]).norm() < 0.5;
  });
  return {arrived, a.stats()};
}

}  // namespace

// A dead end the local horizon cannot see past: the drone stops getting
// closer, searches a detour on its own map and flies round the cup.
TEST(AgentStall, ADeadEndIsLeftByADetour) {
  const auto [arrived, stats] = fly_cup(6.0, 90.0);
  EXPECT_TRUE(arrived) << "detours " << stats.detours << " escapes " << stats.escapes << " failures "
                       << stats.plan_failures;
  EXPECT_GE(stats.detours, 1u);
}

// Plans failing in a row in front of the cup's bottom: the detour comes
// after detour_after_failures of them, not after the progress timeout
// (here longer than the flight).
TEST(AgentStall, FailedPlansBringTheDetourWithoutWaitingForTheTimeout) {
  const auto [arrived, stats] = fly_cup(1e6, 60.0);
  EXPECT_TRUE(arrived) << "detours " << stats.detours << " failures " << stats.plan_failures;
  EXPECT_GE(stats.failure_detours, 1u);
  EXPECT_EQ(stats.failure_detours, stats.detours);  // the timeout never ran out
}

// The control: without either trigger (a progress timeout longer than the
// flight, no detour after failed plans) the same drone stays in the cup.
TEST(AgentStall, WithoutTheDetourTheCupHoldsTheDrone) {
  const auto [arrived, stats] = fly_cup(1e6, 60.0, 1000000);
  EXPECT_FALSE(arrived);
  EXPECT_EQ(stats.detours, 0u);
}

// A drone the map has closed in around: three trunks round its start, the
// inflation closing the 0.65 m gaps between them. Its plans from the free
// pocket fail (a free start is checked strictly); after escape_after
// failures at rest it plans across the inflated band (edge_exits) and
// flies out to its goal. With escapes off it stays.
std::pair<bool, agent::AgentStats> fly_pocket(bool escapes) {
  // The pocket of LocalPlanner.ADroneTheMapClosedInAroundLeavesAcrossTheInflatedBandWhenAllowed.
  map::VoxelGrid m(opt::test::forest_grid_config());
  const Vec3 start(10, 0, 1.5);
  std::vector<opt::test::Cylinder> trunks;
  for (int k = 0; k < 3; ++k) {
    const double a = M_PI / 3.0 + 2.0 * M_PI * k / 3.0;
    trunks.push_back({start.x() + 0.78 * std::cos(a), start.y() + 0.78 * std::sin(a), 0.35});
  }
  opt::test::fill_grid(m, trunks);
  EXPECT_EQ(m.state(start), map::CellState::kFree);
  AgentConfig c = line_config(1, FormationMode::kNone);
  c.starts = {start};
  c.goals = {Vec3(16, 0, 1.5)};
  c.additions.escapes = escapes;
  c.planner.time_budget_ms = 50.0;  // the mechanism, not the speed (sanitizer builds)
  c.detour_budget_ms = 500.0;
  Agent a(c, 0, m);
  const bool arrived = fly_one(a, start, 30.0, [&](double t, const State& st) {
    EXPECT_FALSE(m.raw_state(st.position) == map::CellState::kOccupied) << "t " << t << " in a trunk";
    return (st.position - c.goals[0]).norm() < 0.5;
  });
  return {arrived, a.stats()};
}

TEST(AgentStall, ADroneTheMapClosedInAroundFliesOutAcrossTheInflatedBand) {
  const auto [arrived, stats] = fly_pocket(true);
  EXPECT_TRUE(arrived) << "failures " << stats.plan_failures << " edge exits " << stats.edge_exits;
  EXPECT_GE(stats.edge_exits, 1u);
}

TEST(AgentStall, WithoutEscapesThePocketHoldsTheDrone) {
  const auto [arrived, stats] = fly_pocket(false);
  EXPECT_FALSE(arrived);
  EXPECT_EQ(stats.edge_exits, 0u);
}

// The seen stretch on a kept trajectory (opt::PlannerConfig::
// seen_stopping_prefix): a slab across the way, x in [6, 7], that the map
// has never seen. Once the stretch the drone could no longer stop short of
// reaches it, the drone replans at once (unseen_replans); the plans into
// it are refused and the drone brakes short of it (unseen_stops) instead
// of flying on into it on its old plan. It may then creep in from rest (a
// hovering drone must be able to start), never enter at speed (inside, it
// may speed up once the stretch ahead is seen again: the slab's far side).
TEST(AgentUnseen, AKeptTrajectoryDoesNotCarryTheDroneIntoUnseenSpaceAtSpeed) {
  map::VoxelGrid m = test::test_grid(Box3(Vec3(-3, -4, 0), Vec3(16, 4, 3)), map::CellState::kUnknown);
  for (double x = -2.95; x < 16; x += 0.1)
    for (double y = -3.95; y < 4; y += 0.1)
      for (double z = 0.05; z < 3; z += 0.1)
        if (x < 6.0 || x > 7.0) m.set_free(Vec3(x, y, z));
  AgentConfig c = line_config(1, FormationMode::kNone);
  c.starts = {Vec3(0, 0, 1)};
  c.goals = {Vec3(12, 0, 1)};
  c.planner.time_budget_ms = 50.0;  // the mechanism, not the speed (sanitizer builds)
  Agent a(c, 0, m);
  double entry_speed = 0.0, fastest = 0.0;
  std::string entered;
  fly_one(a, c.starts[0], 20.0, [&](double t, const State& st) {
    fastest = std::max(fastest, st.velocity.norm());
    if (entered.empty() && m.raw_state(st.position) == map::CellState::kUnknown) {
      entry_speed = st.velocity.norm();
      entered = "t " + std::to_string(t) + " x " + std::to_string(st.position.x());
    }
    return false;
  });
  EXPECT_GT(fastest, 1.0) << "the drone never got going";
  EXPECT_GE(a.stats().unseen_replans, 1u);
  EXPECT_GE(a.stats().unseen_stops, 1u);
  EXPECT_LT(entry_speed, 0.6) << "entered the unseen slab at speed (" << entered << "); replans "
                             << a.stats().unseen_replans << ", stops " << a.stats().unseen_stops << ", failures "
                             << a.stats().plan_failures;
}

namespace {

/// A wall across the way at x = 6 (|y| <= 8, floor to ceiling, fully
/// known) with a slot at y = 5, 0.7 m wide: open on the inflated map, but
/// too narrow for the detour's clearance (AgentPolicy::detour_clearance),
/// so a detour goes round the wall's end; the local planner's own search
/// (3 m round the line) does not reach it. A neighbour (drone 1) flies
/// through the slot ahead of drone 0 (from x = 4 in the first 2 s, re-sending
/// its trajectory every 0.1 s; `neighbour`: whether there is one, and
/// `fresh`: whether its messages are stamped now or 3 s old; none from
/// `quiet_from` on). Drone 0 flies
/// from (0, 0, 1) to (12, 0, 1), perfect tracking; returns y where it
/// passes the wall (infinity if it never does) and its stats.
std::pair<double, agent::AgentStats> fly_wall_behind_a_neighbour(bool neighbour, bool trails, bool fresh = true,
                                                                 double quiet_from = 1e9) {
  map::VoxelGrid m = test::test_grid(Box3(Vec3(-3, -9, 0), Vec3(16, 9, 3)), map::CellState::kFree);
  for (double z = 0.05; z < 3.0; z += 0.1)
    for (double y = -8.0; y <= 8.0; y += 0.05)
      if (std::abs(y - 5.0) > 0.35 + 0.05 + 1e-9) m.set_occupied(Vec3(6.0, y, z));  // faces 0.7 m apart
  AgentConfig c = line_config(2, FormationMode::kNone);
  c.starts = {Vec3(0, 0, 1), Vec3(4, 5.0, 1)};
  c.goals = {Vec3(12, 0, 1), Vec3(14, 8, 1)};
  c.additions.trails = trails;
  c.policy.trail_period = 0.02;    // the neighbour below flies fast
  c.planner.time_budget_ms = 50.0;  // the mechanism, not the speed (sanitizer builds)
  c.detour_budget_ms = 500.0;
  Agent a(c, 0, m);
  ControlPoints q(3, 8);
  const Vec3 way[8] = {{4, 5.0, 1}, {4, 5.0, 1}, {6, 5.0, 1}, {8, 5.0, 1}, {10, 5, 1}, {14, 8, 1}, {14, 8, 1}, {14, 8, 1}};
  for (int k = 0; k < 8; ++k) q.col(k) = way[k];
  const spline::UniformBSpline other(q, 3, 2.0 / 5.0, 0.0);
  double passed = std::numeric_limits<double>::infinity();
  fly_one(a, c.starts[0], 40.0, [&](double t, const State& st) {
    if (neighbour && t < quiet_from && std::fmod(t + 1e-9, 0.1) < 0.02) {  // for the next step
      comm::TrajectoryMsg msg{1, 1, agent::to_data(other)};
      msg.stamp = fresh ? t : t - 3.0;
      a.on_message(msg, t);
    }
    EXPECT_FALSE(m.raw_state(st.position) == map::CellState::kOccupied) << "t " << t << " in the wall";
    if (st.position.x() > 6.0) passed = st.position.y();
    return std::isfinite(passed);
  });
  return {passed, a.stats()};
}

}  // namespace

// Alone, the drone's detour goes round the wall's end (the slot is
// narrower than the detour's clearance). A neighbour that flew through the
// slot shows it passable: the detour takes it (hinted cells need no
// clearance), counted as a detour along a trail. With trails off, or a
// neighbour whose messages are stale (not where its trajectory says), or
// one that has gone quiet since it flew the slot, the drone goes round as
// alone.
TEST(AgentTrails, ADetourTakesTheSlotANeighbourFlewThrough) {
  const auto [alone, s0] = fly_wall_behind_a_neighbour(false, true);
  EXPECT_GT(std::abs(alone), 7.9) << "detours " << s0.detours << " failures " << s0.plan_failures;
  EXPECT_GE(s0.detours, 1u);
  EXPECT_EQ(s0.trail_detours, 0u);
  const auto [behind, s1] = fly_wall_behind_a_neighbour(true, true);
  EXPECT_NEAR(behind, 5.0, 0.3) << "detours " << s1.detours << " along a trail " << s1.trail_detours << " failures "
                         << s1.plan_failures;
  EXPECT_GE(s1.trail_detours, 1u);
  const auto [off, s2] = fly_wall_behind_a_neighbour(true, false);
  EXPECT_GT(std::abs(off), 7.9);
  EXPECT_EQ(s2.trail_detours, 0u);
  const auto [stale, s3] = fly_wall_behind_a_neighbour(true, true, false);
  EXPECT_GT(std::abs(stale), 7.9);
  EXPECT_EQ(s3.trail_detours, 0u);
  // Heard while it flew the slot (until 1 s), stale (0.8 s later) when
  // drone 0 searches its detour: its trail is left out.
  const auto [quiet, s4] = fly_wall_behind_a_neighbour(true, true, true, 1.0);
  EXPECT_GT(std::abs(quiet), 7.9) << "detours " << s4.detours << " along a trail " << s4.trail_detours;
  EXPECT_EQ(s4.trail_detours, 0u);
}

// Out of the cup the detour leads away from the goal for longer than the
// progress timeout (2 s here): the drone flying it makes progress along it
// and is not taken for stuck (no place on its way avoided, no new search
// for that reason).
TEST(AgentStall, ADetourThatLeadsAwayFromTheGoalIsProgress) {
  const auto [arrived, stats] = fly_cup(2.0, 90.0);
  EXPECT_TRUE(arrived) << "detours " << stats.detours << " failures " << stats.plan_failures;
  EXPECT_GE(stats.detours, 1u);
  EXPECT_EQ(stats.detour_avoids, 0u);
}


// A neighbour hovers in a tunnel too narrow to pass it (walls at |y| =
// 0.9, floor and ceiling at z = 0.3 and 1.7, 0.3 m inflation: 1.2 m by
// 0.8 m free), on the way of a drone flying at speed: the drone comes to
// rest short of it and stays there (no plan through the neighbour).
TEST(AgentStall, ADroneComesToRestShortOfANeighbourBlockingATunnel) {
  map::VoxelGrid m = test::test_grid(Box3(Vec3(-3, -3, 0), Vec3(16, 3, 3)), map::CellState::kFree);
  for (double x = 1.05; x < 14.0; x += 0.1)
    for (double z = 0.05; z < 3.0; z += 0.1)
      for (const double y : {-0.95, 0.95}) m.set_occupied(Vec3(x, y, z));
  for (double x = 1.05; x < 14.0; x += 0.1)
    for (double y = -0.95; y < 1.0; y += 0.1)
      for (const double z : {0.35, 1.65}) m.set_occupied(Vec3(x, y, z));  // floor and ceiling
  AgentConfig c = line_config(2, FormationMode::kNone);
  c.starts = {Vec3(0, 0, 1), Vec3(9, 0, 1)};
  c.goals = {Vec3(13, 0, 1), Vec3(9, 0, 1)};
  c.planner.time_budget_ms = 50.0;  // the mechanism, not the speed (sanitizer builds)
  Agent a(c, 0, m);
  ControlPoints q(3, 7);
  for (int k = 0; k < 7; ++k) q.col(k) = c.starts[1];
  // At rest until t = 20 (knot spans within comm::ValidationLimits::max_knot_span).
  const spline::UniformBSpline hover(q, 3, 5.0, 0.0);
  double closest = std::numeric_limits<double>::infinity(), fastest = 0.0, rest_at = -1.0;
  fly_one(a, c.starts[0], 15.0, [&](double t, const State& st) {
    if (std::fmod(t + 1e-9, 0.1) < 0.02) {
      comm::TrajectoryMsg msg{1, 1, agent::to_data(hover)};
      msg.stamp = t;
      a.on_message(msg, t);
    }
    closest = std::min(closest, (st.position - c.starts[1]).norm());
    fastest = std::max(fastest, st.velocity.norm());
    if (fastest > 1.0 && rest_at < 0.0 && st.velocity.norm() < 0.05) rest_at = t;
    return false;
  });
  EXPECT_GT(fastest, 1.0) << "the drone never got going";
  EXPECT_GE(a.stats().emergency_stops, 1u);
  EXPECT_GT(rest_at, 0.0) << "never came to rest; closest " << closest;
  // No closer than a plan may come to a neighbour (a first version of this
  // test sent a hover with 20 s knot spans, which every agent refuses, and
  // asserted 0.8 m against a neighbour it never heard).
  EXPECT_GT(closest, c.planner.conflict_distance)
      << "stops " << a.stats().emergency_stops << ", failures " << a.stats().plan_failures;
  EXPECT_GE(a.stats().messages_accepted, 100u) << "the neighbour was not heard: this test tests nothing";
  EXPECT_EQ(a.stats().messages_refused, 0u);
}

// Escape points never lead through a neighbour. A closed shaft (walls
// 0.55 m round the drone on all four sides, floor to ceiling; no way to the
// goal) whose only escape points are straight up; a neighbour hovers 1 m
// above. Alone, the failing drone tries its escapes up the shaft; under
// the neighbour it tries none (two drones wedged one above the other in
// the dense forest each flew at the other for 90 s) and never comes closer
// to it than it started.
TEST(AgentStall, NoEscapeLeadsThroughANeighbour) {
  auto fly = [](bool neighbour) {
    map::VoxelGrid m = test::test_grid(Box3(Vec3(-3, -3, 0), Vec3(16, 3, 3)), map::CellState::kFree);
    const Vec3 start(5, 0, 0.8), above(5, 0, 1.8);
    for (double z = 0.05; z < 3.0; z += 0.1)
      for (double u = -0.55; u <= 0.55 + 1e-9; u += 0.05)
        for (const Vec3& side : {Vec3(u, -0.55, 0), Vec3(u, 0.55, 0), Vec3(-0.55, u, 0), Vec3(0.55, u, 0)})
          m.set_occupied(Vec3(start.x() + side.x(), start.y() + side.y(), z));
    // Alone: a one-drone swarm (a drone of two that hears nobody takes
    // its separation layer instead of escaping).
    AgentConfig c = line_config(neighbour ? 2 : 1, FormationMode::kNone);
    c.starts = {start};
    c.goals = {Vec3(12, 0, 1)};
    if (neighbour) {
      c.starts.push_back(above);
      c.goals.push_back(above);
    }
    c.planner.time_budget_ms = 50.0;  // the mechanism, not the speed (sanitizer builds)
    c.detour_budget_ms = 500.0;
    Agent a(c, 0, m);
    ControlPoints q(3, 7);
    for (int k = 0; k < 7; ++k) q.col(k) = above;
    const spline::UniformBSpline hover(q, 3, 5.0, 0.0);  // at rest until t = 20
    double closest = std::numeric_limits<double>::infinity();
    fly_one(a, start, 10.0, [&](double t, const State& st) {
      if (neighbour && std::fmod(t + 1e-9, 0.1) < 0.02) {
        comm::TrajectoryMsg msg{1, 1, agent::to_data(hover)};
        msg.stamp = t;
        a.on_message(msg, t);
      }
      EXPECT_FALSE(m.raw_state(st.position) == map::CellState::kOccupied) << "t " << t << " in the wall";
      closest = std::min(closest, (st.position - above).norm());
      return false;
    });
    return std::make_pair(a.stats(), closest);
  };
  const auto [alone, alone_closest] = fly(false);
  EXPECT_GE(alone.plan_failures, 3u) << "the shaft should hold the drone";
  EXPECT_GE(alone.escapes, 1u) << "alone, the way up is an escape (the control); failures " << alone.plan_failures
                               << " replans " << alone.replans << " detours " << alone.detours << " stops "
                               << alone.emergency_stops << " creeps " << alone.creeps << " edge " << alone.edge_exits;
  const auto [under, under_closest] = fly(true);
  EXPECT_GE(under.plan_failures, 3u);
  EXPECT_GE(under.messages_accepted, 90u) << "the neighbour was not heard: this test tests nothing";
  EXPECT_EQ(under.escapes, 0u) << "escaped toward the neighbour; failures " << under.plan_failures;
  EXPECT_GT(under_closest, 1.0 - 0.05) << "came closer to the neighbour than it started";
}
