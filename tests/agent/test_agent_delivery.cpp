// The delivery protocol over a lossy, delayed link (docs/integration.md,
// "Delivery"): a lost core is recovered, a lost core planner is replaced,
// old messages are refused and counted, neighbours that fall silent become
// stale and then lost, and every drone keeps announcing itself.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <deque>
#include <functional>

#include "vcore/agent/agent.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "agent_fixtures.hpp"
#include "../../src/agent/layer_rule.hpp"
#include "vcore/opt/cost_terms.hpp"
#include "vcore/opt/local_planner.hpp"

using namespace vcore;
using agent::Agent;
using agent::AgentConfig;
using agent::FormationMode;

namespace {

using test::free_map;
using test::line_config;

/// Drop rule: (message, from, to, send time) -> true to lose it.
using DropRule = std::function<bool(const comm::Message&, int, int, double)>;

/// N agents flying their trajectories exactly, every message through a link
/// with a constant latency and a drop rule.
struct Swarm {
  AgentConfig cfg;
  map::VoxelGrid map = free_map();
  std::vector<Agent> agents;
  std::vector<State> st;
  std::vector<std::optional<spline::UniformBSpline>> exec;
  struct InFlight {
    InFlight(double d, int j, const comm::Message& m) : due(d), to(j), msg(m) {}
    double due;
    int to;
    comm::Message msg;
  };
  std::deque<InFlight> wire;
  double latency = 0.0;
  DropRule drop = [](const comm::Message&, int, int, double) { return false; };
  double t = 0.0;
  static constexpr double kDt = 0.02;
  /// Own trajectory messages sent by each drone, with their send times.
  std::vector<std::vector<std::pair<double, comm::TrajectoryMsg>>> sent_traj;

  explicit Swarm(const AgentConfig& c) : cfg(c) {
    for (int i = 0; i < c.num_drones; ++i) {
      agents.emplace_back(c, i, map);
      st.push_back(State{c.starts[i], Vec3::Zero(), Vec3::Zero()});
    }
    exec.resize(c.num_drones);
    sent_traj.resize(c.num_drones);
  }

  void step() {
    const int n = cfg.num_drones;
    for (auto it = wire.begin(); it != wire.end();) {
      if (it->due <= t + 1e-12) {
        agents[it->to].on_message(it->msg, t);
        it = wire.erase(it);
      } else {
        ++it;
      }
    }
    for (int i = 0; i < n; ++i) {
      agents[i].on_odometry(st[i], t);
      auto r = agents[i].step(t);
      if (r.trajectory) exec[i] = *r.trajectory;
      for (auto& m : r.outbox) {
        if (const auto* tm = std::get_if<comm::TrajectoryMsg>(&m)) sent_traj[i].emplace_back(t, *tm);
        const DroneId to = comm::receiver_of(m);
        for (int j = 0; j < n; ++j) {
          if (j == i || (to != comm::kBroadcast && to != j) || drop(m, i, j, t)) continue;
          wire.emplace_back(t + latency, j, m);
        }
      }
    }
    for (int i = 0; i < n; ++i)
      if (exec[i]) {
        const double te = std::min(t + kDt, exec[i]->end_time());
        st[i] = State{exec[i]->position(te), t + kDt < exec[i]->end_time() ? exec[i]->velocity(te) : Vec3::Zero(),
                      Vec3::Zero()};
      }
    t += kDt;
  }
  void run_until(double t_end) {
    while (t < t_end - 1e-9) step();
  }
};

}  // namespace

// The core planner's only broadcast of the initial core is lost for drone 2
// (the failure that kept a drone on the ground for a whole trial): drone 2
// announces a hold trajectory without a core, the others relay theirs, and
// drone 2 flies within a second or two.
TEST(AgentDelivery, LostInitialCoreIsRecovered) {
  Swarm s(line_config(3, FormationMode::kVirtualCore));
  s.drop = [](const comm::Message& m, int from, int to, double t) {
    return from == 0 && to == 2 && t < 0.01 && std::holds_alternative<comm::CoreTrajectoryMsg>(m);
  };
  s.run_until(0.2);
  EXPECT_EQ(s.agents[2].core(), nullptr) << "the drop rule did not drop the first core";
  s.run_until(2.0);
  ASSERT_NE(s.agents[2].core(), nullptr) << "the lost core never reached drone 2";
  EXPECT_EQ(s.agents[2].core_issuer(), 0);
  EXPECT_EQ(s.agents[2].core_version(), s.agents[0].core_version());
  EXPECT_TRUE(s.agents[2].trajectory().has_value());
  std::uint64_t relays = 0;
  for (const Agent& a : s.agents) relays += a.stats().core_relays + a.stats().core_resends;
  EXPECT_GE(relays, 1u);
  // While it waited, drone 2 said where it holds (a rest trajectory, no core key).
  ASSERT_FALSE(s.sent_traj[2].empty());
  const comm::TrajectoryMsg& hold = s.sent_traj[2].front().second;
  EXPECT_EQ(hold.core_issuer, -1);
  EXPECT_NEAR((hold.spline.control_points.col(0) - s.cfg.starts[2]).norm(), 0.0, 1e-9);
  EXPECT_EQ(s.agents[2].stats().core_timeouts, 0u);
  s.run_until(25.0);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(s.agents[i].arrived()) << "drone " << i;
}

// Nothing from the core planner (drone 0) reaches anyone for 6 s: drone 1
// plans the initial core itself after core_wait_timeout (+0.25 s for its
// rank), drone 2 adopts it instead of planning a third one, and once drone
// 0 is heard its core (version 1) replaces the stand-in (version 0)
// everywhere.
TEST(AgentDelivery, LostCorePlannerIsReplacedThenSuperseded) {
  Swarm s(line_config(3, FormationMode::kVirtualCore));
  s.drop = [](const comm::Message&, int from, int, double t) { return from == 0 && t < 6.0; };
  s.run_until(3.0);
  EXPECT_EQ(s.agents[1].core(), nullptr);
  EXPECT_EQ(s.agents[2].core(), nullptr);
  s.run_until(5.0);
  ASSERT_NE(s.agents[1].core(), nullptr);
  ASSERT_NE(s.agents[2].core(), nullptr);
  EXPECT_EQ(s.agents[1].stats().core_timeouts, 1u);
  EXPECT_EQ(s.agents[2].stats().core_timeouts, 0u) << "drone 2 planned a core of its own instead of adopting drone 1's";
  EXPECT_EQ(s.agents[2].core_issuer(), 1);
  EXPECT_EQ(s.agents[2].core_version(), 0u);
  s.run_until(8.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.agents[i].core_issuer(), 0) << "drone " << i;
    EXPECT_EQ(s.agents[i].core_version(), 1u) << "drone " << i;
  }
}

// A reordered (older) trajectory is refused and counted as stale; a re-send
// of the one held is accepted.
TEST(AgentDelivery, OlderTrajectoryIsRefusedAsStale) {
  const auto m = free_map();
  const AgentConfig c = line_config(2, FormationMode::kNone);
  Agent a(c, 0, m);
  comm::SplineData d;
  d.degree = 3;
  d.knot_span = 0.5;
  d.control_points = ControlPoints::Zero(3, 6);
  for (int i = 0; i < 6; ++i) d.control_points.col(i) = Vec3(i, 1, 1);
  comm::TrajectoryMsg t5{1, 5, d};
  t5.stamp = 0.5;
  a.on_message(t5, 0.5);
  comm::TrajectoryMsg t3{1, 3, d};
  t3.stamp = 0.4;
  a.on_message(t3, 0.6);
  EXPECT_EQ(a.stats().messages_stale, 1u);
  EXPECT_EQ(a.message_stats().refused(comm::MessageKind::kTrajectory, comm::Rejection::kStale), 1u);
  t5.stamp = 1.5;  // re-send
  a.on_message(t5, 1.5);
  EXPECT_EQ(a.stats().messages_stale, 1u);
  EXPECT_EQ(a.message_stats().accepted(comm::MessageKind::kTrajectory), 2u);
}

// A neighbour that stops sending is stale after neighbour_stale_age and lost
// after neighbour_lost_age (counted once each); a message from it again
// brings it back.
TEST(AgentDelivery, SilentNeighbourBecomesStaleThenLostThenBack) {
  Swarm s(line_config(2, FormationMode::kNone));
  s.drop = [](const comm::Message&, int from, int, double t) { return from == 1 && t > 0.51 && t < 6.0; };
  const AgentConfig& c = s.cfg;
  s.run_until(0.6);
  double last = -1.0;  // the last message drone 0 got from drone 1
  for (const auto& [when, msg] : s.sent_traj[1])
    if (when <= 0.51) last = when;
  ASSERT_GE(last, 0.0);
  s.run_until(last + c.neighbour_stale_age - 0.1);
  EXPECT_EQ(s.agents[0].stats().neighbours_stale, 0u);
  s.run_until(last + c.neighbour_stale_age + 0.1);
  EXPECT_EQ(s.agents[0].stats().neighbours_stale, 1u);
  EXPECT_EQ(s.agents[0].stats().neighbours_lost, 0u);
  s.run_until(last + c.neighbour_lost_age - 0.1);
  EXPECT_EQ(s.agents[0].stats().neighbours_lost, 0u);
  s.run_until(last + c.neighbour_lost_age + 0.1);
  EXPECT_EQ(s.agents[0].stats().neighbours_lost, 1u);
  EXPECT_EQ(s.agents[1].stats().neighbours_lost, 0u) << "drone 1 hears drone 0 all along";
  s.run_until(9.0);
  EXPECT_EQ(s.agents[0].stats().neighbours_lost, 1u) << "lost again after it was heard again";
}

// Every drone confirms its trajectory at least every rebroadcast_period,
// also when it does not replan (near its goal, or arrived).
TEST(AgentDelivery, TrajectoryIsConfirmedEveryPeriod) {
  Swarm s(line_config(2, FormationMode::kNone));
  s.run_until(20.0);
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(s.agents[i].arrived()) << "drone " << i;
    const auto& v = s.sent_traj[i];
    ASSERT_FALSE(v.empty());
    double worst = 0.0;
    for (std::size_t k = 1; k < v.size(); ++k) worst = std::max(worst, v[k].first - v[k - 1].first);
    worst = std::max(worst, s.t - Swarm::kDt - v.back().first);
    EXPECT_LE(worst, s.cfg.rebroadcast_period + Swarm::kDt + 1e-9) << "drone " << i;
    EXPECT_GE(s.agents[i].stats().trajectory_resends, 1u);
    for (const auto& [when, msg] : v) EXPECT_DOUBLE_EQ(msg.stamp, when);
  }
}

// With 200 ms latency and every third message lost, a 3-drone formation
// still arrives without coming closer than the conflict distance.
TEST(AgentDelivery, FormationArrivesOverALossyDelayedLink) {
  Swarm s(line_config(3, FormationMode::kVirtualCore));
  s.latency = 0.2;
  std::uint64_t k = 0;
  s.drop = [&k](const comm::Message&, int, int, double) { return (++k % 3) == 0; };
  double min_pair = 1e9;
  while (s.t < 30.0) {
    s.step();
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j) min_pair = std::min(min_pair, (s.st[i].position - s.st[j].position).norm());
    bool all = true;
    for (const Agent& a : s.agents) all = all && a.arrived();
    if (all) break;
  }
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(s.agents[i].arrived()) << "drone " << i;
  EXPECT_GT(min_pair, 0.6);
}

// The margin of a neighbour widens both the conflict check and J_w.
TEST(AgentDelivery, NeighbourMarginWidensConflictAndClearance) {
  // Both at rest, 0.8 m apart.
  ControlPoints q(3, 6);
  for (int i = 0; i < 6; ++i) q.col(i) = Vec3(0, 0, 1);
  const spline::UniformBSpline mine(q, 3, 0.5, 0.0);
  ControlPoints p = q;
  p.row(1).setConstant(0.8);
  std::vector<opt::Neighbour> nb{opt::Neighbour{1, spline::UniformBSpline(p, 3, 0.5, 0.0), 0.0}};
  EXPECT_FALSE(opt::first_conflict(mine, nb, 0.0, mine.end_time(), 0.05, 0.6).has_value());
  nb[0].margin = 0.3;
  EXPECT_TRUE(opt::first_conflict(mine, nb, 0.0, mine.end_time(), 0.05, 0.6).has_value());

  opt::ReciprocalCost cost(opt::ReciprocalCost::Config{1.0, 2.0, 1.0});
  nb[0].margin = 0.0;
  cost.set_neighbours(&nb);
  opt::SplineView v{q, 3, 0.5, 0.0, 0};
  ControlPoints g = ControlPoints::Zero(3, 6);
  const double c0 = cost.evaluate(v, g);
  nb[0].margin = 0.5;
  cost.set_neighbours(&nb);
  g.setZero();
  const double c1 = cost.evaluate(v, g);
  EXPECT_GT(c1, c0);
  EXPECT_NEAR(c0, 6 * 0.2 * 0.2, 1e-9);  // every point 0.8 m from it, C = 1.0
  EXPECT_NEAR(c1, 6 * 0.7 * 0.7, 1e-9);  // C = 1.5
}

// A lost neighbour is not forgotten while it may still fly: vcore avoids it
// on its slot of the core it last reported (with lost_margin); a baseline
// has no such guess and leaves it out.
TEST(AgentDelivery, LostNeighbourIsAvoidedOnItsCoreSlot) {
  for (const FormationMode mode : {FormationMode::kVirtualCore, FormationMode::kNone}) {
    Swarm s(line_config(2, mode));
    s.drop = [](const comm::Message&, int from, int, double t) { return from == 1 && t > 0.5; };
    s.run_until(0.5 + s.cfg.neighbour_lost_age + 1.0);
    ASSERT_EQ(s.agents[0].stats().neighbours_lost, 1u) << to_string(mode);
    const auto av = s.agents[0].avoided(s.t);
    if (mode == FormationMode::kNone) {
      EXPECT_TRUE(av.empty()) << "a baseline keeps avoiding a lost drone";
      continue;
    }
    // At its slot, and at its slot on the separation layer it takes when it
    // hears nobody (Additions::lost_link_layer, the rule it flies itself).
    ASSERT_EQ(av.size(), 2u);
    EXPECT_EQ(av[0].id, 1);
    EXPECT_DOUBLE_EQ(av[0].margin, s.cfg.lost_margin);
    ASSERT_NE(s.agents[0].core(), nullptr);
    // Two drones: the core is the centroid, drone 1's offset is half their spacing.
    const Vec3 expect = s.agents[0].core()->position(s.t) + 0.5 * (s.cfg.starts[1] - s.cfg.starts[0]);
    EXPECT_LT((av[0].position - expect).norm(), 1e-9);
    EXPECT_EQ(av[1].id, 1);
    EXPECT_DOUBLE_EQ(av[1].margin, s.cfg.lost_margin);
    EXPECT_LT((av[1].position.head<2>() - expect.head<2>()).norm(), 1e-9);
    EXPECT_NEAR(std::abs(av[1].position.z() - expect.z()), s.cfg.policy.lost_link_altitude_offset, 1e-9);
    // Drone 1 really flies on its own plan toward that slot, on its layer:
    // the guess is close.
    EXPECT_LT((av[1].position - s.st[1].position).norm(), 1.0);
  }
  // Without the layer rule: its slot only, and no ceiling.
  AgentConfig c = line_config(2, FormationMode::kVirtualCore);
  c.additions.lost_link_layer = false;
  Swarm s(c);
  s.drop = [](const comm::Message&, int from, int, double t) { return from == 1 && t > 0.5; };
  s.run_until(0.5 + s.cfg.neighbour_lost_age + 1.0);
  EXPECT_EQ(s.agents[0].avoided(s.t).size(), 1u);
  EXPECT_EQ(s.agents[0].stats().layer_ceilings, 0u);
}

// Three drones, drone 1 silent: it takes its separation layer (it hears
// nobody); drones 0 and 2 still hear each other, stay on the formation's
// altitude and plan under a soft ceiling short of drone 1's layer.
TEST(AgentDelivery, TheOthersKeepOffASilentDronesLayer) {
  Swarm s(line_config(3, FormationMode::kVirtualCore));
  s.drop = [](const comm::Message&, int from, int to, double t) { return (from == 1 || to == 1) && t > 0.5; };
  s.run_until(0.5 + s.cfg.policy.lost_link_age + 2.0);
  EXPECT_EQ(s.agents[1].stats().lost_link_layers, 1u);
  EXPECT_EQ(s.agents[0].stats().lost_link_layers, 0u);
  EXPECT_EQ(s.agents[2].stats().lost_link_layers, 0u);
  EXPECT_GT(s.agents[0].stats().layer_ceilings, 0u);
  EXPECT_GT(s.agents[2].stats().layer_ceilings, 0u);
  EXPECT_EQ(s.agents[1].stats().layer_ceilings, 0u);  // on its layer it is the one avoided
}

// Where a drone keeps off a quiet neighbour's layer (goal at 1.0 m, layer
// at 1.8 m: middle 1.4 m, "beyond it" from 2.2 m), case by case.
TEST(AgentDelivery, TheLayerBoundCases) {
  using Limits = opt::AltitudeCost::Limits;
  const double inf = std::numeric_limits<double>::infinity();
  auto bound = [&](double z, double layer, bool far) {
    Limits l;
    agent::detail::tighten_layer_bound(l, z, 1.0, layer, far);
    return l;
  };
  // Below the middle: a ceiling at the middle.
  Limits l = bound(1.0, 1.8, true);
  EXPECT_DOUBLE_EQ(l.z_max, 1.4);
  EXPECT_EQ(l.z_min, -inf);
  // Between the middle and the layer's far side: held where it is, never
  // pulled down faster than it can fly.
  l = bound(1.9, 1.8, true);
  EXPECT_DOUBLE_EQ(l.z_max, 1.9);
  // Beyond the layer by as much again, far from its goal: stays beyond it.
  l = bound(2.3, 1.8, true);
  EXPECT_DOUBLE_EQ(l.z_min, 2.2);
  EXPECT_EQ(l.z_max, inf);
  // ... and over its goal it may come down (held from climbing only).
  l = bound(2.3, 1.8, false);
  EXPECT_DOUBLE_EQ(l.z_max, 2.3);
  EXPECT_EQ(l.z_min, -inf);
  // A layer below the goal: the mirror image.
  l = bound(1.0, 0.2, true);
  EXPECT_DOUBLE_EQ(l.z_min, 0.6);
  l = bound(-0.3, 0.2, true);
  EXPECT_DOUBLE_EQ(l.z_max, -0.2);
  // Two quiet neighbours tighten one bound.
  l = Limits{};
  agent::detail::tighten_layer_bound(l, 1.0, 1.0, 1.8, true);
  agent::detail::tighten_layer_bound(l, 1.0, 1.0, 1.6, true);
  EXPECT_DOUBLE_EQ(l.z_max, 1.3);
  // Kept a conflict distance (0.5 m) off the layer where the middle is
  // nearer: the ceiling at 1.3 m, "beyond it" from 2.3 m.
  auto kept = [&](double z, double layer, bool far) {
    Limits k;
    agent::detail::tighten_layer_bound(k, z, 1.0, layer, far, 0.5);
    return k;
  };
  EXPECT_DOUBLE_EQ(kept(1.0, 1.8, true).z_max, 1.3);
  EXPECT_DOUBLE_EQ(kept(2.25, 1.8, true).z_max, 2.25) << "not beyond yet: held where it is";
  EXPECT_DOUBLE_EQ(kept(2.4, 1.8, true).z_min, 2.3);
  EXPECT_DOUBLE_EQ(kept(1.0, 0.2, true).z_min, 0.7);
  // A layer far off: the middle is the farther, and stays.
  EXPECT_DOUBLE_EQ(kept(1.0, 3.0, true).z_max, 2.0);
}

// The drone that hears nobody, on its own layer (goal at 1.0 m): a floor
// at a layer above and a ceiling 0.1 m over it (mirrored for one below),
// never beyond where it is.
TEST(AgentDelivery, TheOwnLayerHoldCases) {
  using Limits = opt::AltitudeCost::Limits;
  auto hold = [&](double z, double layer) {
    Limits l;
    agent::detail::hold_own_layer(l, z, 1.0, layer, 0.1);
    l.validate();
    return l;
  };
  Limits l = hold(1.8, 1.8);  // on it
  EXPECT_DOUBLE_EQ(l.z_min, 1.8);
  EXPECT_DOUBLE_EQ(l.z_max, 1.9);
  l = hold(1.2, 1.8);  // still climbing: held from sinking only
  EXPECT_DOUBLE_EQ(l.z_min, 1.2);
  EXPECT_DOUBLE_EQ(l.z_max, 1.9);
  l = hold(2.0, 1.8);  // above it: may come down to it, no higher
  EXPECT_DOUBLE_EQ(l.z_min, 1.8);
  EXPECT_DOUBLE_EQ(l.z_max, 2.0);
  l = hold(0.5, 0.2);  // a layer below the goal: the mirror image
  EXPECT_DOUBLE_EQ(l.z_max, 0.5);
  EXPECT_DOUBLE_EQ(l.z_min, 0.1);
  l = hold(0.05, 0.2);
  EXPECT_DOUBLE_EQ(l.z_max, 0.2);
  EXPECT_DOUBLE_EQ(l.z_min, 0.05);
}

// The way to the layer cut short (AgentPolicy::lost_link_climb_distance):
// the goal moves to the point that far along the way (horizontally), the
// via points beyond it are dropped, the goal velocity follows the way.
TEST(AgentDelivery, TheClimbCutsTheWayShort) {
  Vec3List via{Vec3(1, 0, 1), Vec3(1, 3, 1)};
  Vec3 goal(5, 3, 1), gv = Vec3::Zero();
  agent::detail::cut_way(Vec3(0, 0, 1), 2.5, via, goal, gv, 1.5);
  ASSERT_EQ(via.size(), 1u);  // (1, 0) kept, (1, 3) beyond
  EXPECT_LT((goal - Vec3(1, 1.5, 1)).norm(), 1e-12);
  EXPECT_LT((gv - Vec3(0, 1.5, 0)).norm(), 1e-12);
  // Horizontal metres: a climbing way is cut by its ground track.
  via.clear();
  goal = Vec3(8, 0, 3);
  agent::detail::cut_way(Vec3(0, 0, 1), 2.0, via, goal, gv, 1.0);
  EXPECT_LT((goal - Vec3(2, 0, 1.5)).norm(), 1e-12);
  EXPECT_LT((gv - Vec3(1, 0, 0)).norm(), 1e-12);
  // A way shorter than the cut is left as it is.
  via = {Vec3(1, 0, 1)};
  goal = Vec3(2, 0, 1);
  gv = Vec3(0.3, 0, 0);
  agent::detail::cut_way(Vec3(0, 0, 1), 2.5, via, goal, gv, 1.5);
  EXPECT_EQ(via.size(), 1u);
  EXPECT_EQ(goal, Vec3(2, 0, 1));
  EXPECT_EQ(gv, Vec3(0.3, 0, 0));
}

// A silent neighbour that this drone sees (Agent::on_sighting) is avoided
// on a straight line from where it was seen, at its velocity, instead of on
// its guessed core slot, while the sighting is fresh; then the guess again.
// Bad sightings are refused and counted, never applied.
TEST(AgentDelivery, SightedSilentNeighbourIsAvoidedWhereItWasSeen) {
  Swarm s(line_config(2, FormationMode::kVirtualCore));
  s.drop = [](const comm::Message&, int from, int, double t) { return from == 1 && t > 0.5; };
  s.run_until(0.5 + s.cfg.neighbour_lost_age + 1.0);
  ASSERT_EQ(s.agents[0].stats().neighbours_lost, 1u);
  Agent& a = s.agents[0];
  // Seen 3 m to the side of where it is, drifting +y at 0.5 m/s.
  const Vec3 seen = s.st[1].position + Vec3(0, 3, 0);
  const Vec3 vel(0, 0.5, 0);
  a.on_sighting(agent::Sighting{1, seen, vel, s.t}, s.t);
  EXPECT_EQ(a.stats().sightings, 1u);
  const double t_seen = s.t;
  s.step();  // the neighbour list follows at the next step
  EXPECT_EQ(a.stats().sighted_tracks, 1u);
  auto av = a.avoided(s.t);
  ASSERT_EQ(av.size(), 1u);
  EXPECT_EQ(av[0].id, 1);
  EXPECT_DOUBLE_EQ(av[0].margin, s.cfg.sighting_margin);
  EXPECT_LT((av[0].position - (seen + vel * (s.t - t_seen))).norm(), 1e-9);
  // Refused: its own id, out of range, non-finite, from the future, not newer.
  const std::uint64_t refused0 = a.stats().sightings_refused;
  a.on_sighting(agent::Sighting{0, seen, vel, s.t}, s.t);
  a.on_sighting(agent::Sighting{2, seen, vel, s.t}, s.t);
  a.on_sighting(agent::Sighting{1, Vec3::Constant(std::nan("")), vel, s.t}, s.t);
  a.on_sighting(agent::Sighting{1, seen, vel, s.t + 1.0}, s.t);
  a.on_sighting(agent::Sighting{1, seen + Vec3(5, 0, 0), vel, t_seen}, s.t);
  EXPECT_EQ(a.stats().sightings_refused, refused0 + 5);
  EXPECT_EQ(a.stats().sightings, 1u);
  // Old: back to the guess on the core slot.
  s.run_until(t_seen + s.cfg.sighting_max_age + 0.1);
  av = a.avoided(s.t);
  ASSERT_EQ(av.size(), 2u);  // its slot, and its slot on its separation layer
  EXPECT_DOUBLE_EQ(av[0].margin, s.cfg.lost_margin);
  EXPECT_DOUBLE_EQ(av[1].margin, s.cfg.lost_margin);
  // A drone that is heard (fresh trajectory) is avoided on it, sighting or not.
  Swarm heard(line_config(2, FormationMode::kVirtualCore));
  heard.run_until(2.0);
  heard.agents[0].on_sighting(agent::Sighting{1, seen, vel, heard.t}, heard.t);
  heard.step();
  EXPECT_EQ(heard.agents[0].stats().sighted_tracks, 0u);
  av = heard.agents[0].avoided(heard.t);
  ASSERT_EQ(av.size(), 1u);
  EXPECT_LT((av[0].position - heard.st[1].position).norm(), 0.5);
}
