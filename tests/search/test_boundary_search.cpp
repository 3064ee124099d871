// Boundary-search state machine (paper section III-B) with a fake clock:
// a small in-test network delivers messages in seeded random orders (with
// duplicates when asked), and a stub agent answers local searches.
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <variant>

#include "vcore/core/error.hpp"
#include "vcore/search.hpp"

using namespace vcore;
using namespace vcore::search;

namespace {

using Msg = std::variant<comm::ActivationMsg, comm::BoundaryResolvedMsg>;
struct Envelope {
  DroneId to;
  Msg msg;
};

/// Drones on a line along x (2 m apart) under a wall along x at y = 3.
struct Net {
  std::vector<BoundarySearch> fsm;
  std::vector<Vec3> pos;
  std::vector<bool> dead;  ///< a dead drone receives nothing and answers nothing
  std::vector<Envelope> queue;
  std::vector<std::vector<SearchOutput>> log;
  /// Stub agent: the local result of drone i for a kSearchLocal action;
  /// nullopt = the agent never answers.
  std::function<std::optional<LocalSearchResult>(int, const SearchAction&)> local;
  std::mt19937 rng;
  bool shuffle = false;
  bool duplicate = false;
  std::uint32_t next_core_version = 10;
  /// true: every resolver issues version next_core_version (as drones that
  /// all held the same core before); false: a shared counter (later = newer).
  bool same_core_version = false;
  std::vector<std::uint32_t> issued_version;  ///< by drone; 0 = none
  int sent_activations = 0;

  Net(int n, unsigned seed, BoundarySearchConfig cfg = {}) : rng(seed) {
    for (int i = 0; i < n; ++i) {
      fsm.emplace_back(i, cfg);
      pos.emplace_back(2.0 * i, 0.0, 1.0);
    }
    dead.assign(n, false);
    issued_version.assign(n, 0);
    log.resize(n);
    local = [](int, const SearchAction&) { return LocalSearchResult{}; };
  }
  PeerPositions peers() const {
    PeerPositions p;
    for (int i = 0; i < static_cast<int>(pos.size()); ++i) p.emplace_back(i, pos[i]);
    return p;
  }
  void post(const Envelope& e) {
    queue.push_back(e);
    if (duplicate) queue.push_back(e);
  }
  void handle(int i, SearchOutput o, double now) {
    log[i].push_back(o);
    for (const auto& a : o.activations) {
      ++sent_activations;
      post({a.receiver, a});
    }
    if (o.broadcast)
      for (int j = 0; j < static_cast<int>(fsm.size()); ++j)
        if (j != i) post({j, *o.broadcast});
    if (o.action.kind == ActionKind::kSearchLocal) {
      if (auto r = local(i, o.action)) handle(i, fsm[i].on_local_result(now, *r, pos[i], peers()), now);
    } else if (o.action.kind == ActionKind::kReplanCore) {
      issued_version[i] = same_core_version ? next_core_version : next_core_version++;
      handle(i, fsm[i].on_core_replanned(now, issued_version[i]), now);
    }
  }
  void initiate(int i, double now, const LargeObstacleReport& rep) {
    handle(i, fsm[i].initiate(now, rep, pos[i], peers()), now);
  }
  /// Deliver until the queue is empty (FIFO, or seeded random order).
  void run(double now) {
    while (!queue.empty()) {
      std::size_t k = 0;
      if (shuffle) k = std::uniform_int_distribution<std::size_t>(0, queue.size() - 1)(rng);
      const Envelope e = queue[k];
      queue.erase(queue.begin() + static_cast<std::ptrdiff_t>(k));
      if (dead[e.to]) continue;
      if (auto* a = std::get_if<comm::ActivationMsg>(&e.msg)) handle(e.to, fsm[e.to].on_activation(*a, now), now);
      if (auto* b = std::get_if<comm::BoundaryResolvedMsg>(&e.msg))
        handle(e.to, fsm[e.to].on_resolved(*b, now), now);
    }
  }
  void tick(double now) {
    for (int i = 0; i < static_cast<int>(fsm.size()); ++i)
      if (!dead[i]) handle(i, fsm[i].tick(now, pos[i], peers()), now);
    run(now);
  }
  int count(int i, ActionKind k) const {
    int c = 0;
    for (const auto& o : log[i]) c += o.action.kind == k;
    return c;
  }
  int count_event(int i, SearchEvent e) const {
    int c = 0;
    for (const auto& o : log[i]) c += o.event == e;
    return c;
  }
  bool all_waiting() const {
    for (std::size_t i = 0; i < fsm.size(); ++i)
      if (!dead[i] && fsm[i].state() != SearchState::kWaiting) return false;
    return true;
  }
  std::string dump() const {
    std::ostringstream os;
    for (std::size_t i = 0; i < log.size(); ++i) {
      os << "drone " << i << " [" << fsm[i].state() << "]:";
      for (const auto& o : log[i])
        if (o.event != SearchEvent::kNone) os << ' ' << o.event << '/' << o.action.kind;
      os << '\n';
    }
    return os.str();
  }
};

LargeObstacleReport wall_report(double x_collision) {
  LargeObstacleReport r;
  r.collision_point = Vec3(x_collision, 3.0, 1.0);
  r.endpoint1 = Vec3(x_collision + 3.0, 3.0, 1.0);
  r.endpoint2 = Vec3(x_collision - 2.0, 3.0, 1.0);
  r.principal_direction = Vec3(-1.0, 0.0, 0.0);  // sign must not matter
  return r;
}

/// Only drone `who` finds free neighbours, at `pb`.
std::function<std::optional<LocalSearchResult>(int, const SearchAction&)> only(int who, Vec3 pb) {
  return [who, pb](int i, const SearchAction&) {
    LocalSearchResult r;
    if (i == who) {
      r.found = true;
      r.boundary_point = pb;
    }
    return std::optional<LocalSearchResult>(r);
  };
}

}  // namespace

TEST(BoundarySearch, SingleSearchResolvedByNeighbour) {
  Net net(5, 1);
  const Vec3 pb(10.0, 3.0, 1.0);
  net.local = only(4, pb);
  net.initiate(2, 1.0, wall_report(4.0));
  ASSERT_EQ(net.log[2].back().event, SearchEvent::kInitiated);
  ASSERT_EQ(net.log[2].back().activations.size(), 2u);
  // The nearest drones along +x and -x.
  std::set<DroneId> first;
  for (const auto& a : net.log[2].back().activations) first.insert(a.receiver);
  EXPECT_EQ(first, (std::set<DroneId>{1, 3}));
  EXPECT_EQ(net.fsm[2].state(), SearchState::kInitiation);
  net.run(1.1);
  EXPECT_TRUE(net.all_waiting()) << net.dump();
  EXPECT_EQ(net.count(4, ActionKind::kReplanCore), 1) << net.dump();
  EXPECT_EQ(net.count_event(3, SearchEvent::kForwarded), 1) << net.dump();
  // Drone 3 searched near the +x endpoint (the one on its side).
  EXPECT_LT((net.log[3].front().action.endpoint - Vec3(7.0, 3.0, 1.0)).norm(), 1e-12);
  for (int i : {0, 1, 2, 3}) {
    ASSERT_EQ(net.count(i, ActionKind::kApplyResolution), 1) << "drone " << i << "\n" << net.dump();
    const SearchAction* a = nullptr;
    for (const auto& o : net.log[i])
      if (o.action.kind == ActionKind::kApplyResolution) a = &o.action;
    EXPECT_EQ(a->resolver, 4);
    EXPECT_LT((a->boundary_point - pb).norm(), 1e-12);
    // g_c = p_b + l_c v_d, v_d = unit(p_b - p_coll) (section III-C).
    EXPECT_LT((a->core_guide_point - Vec3(11.5, 3.0, 1.0)).norm(), 1e-12);
    EXPECT_EQ(a->core_version, 10u);
  }
  for (int i = 0; i < 5; ++i) EXPECT_EQ(net.fsm[i].last_resolution_key(), (SearchKey{1.0, 2})) << i;
  // Return to waiting: the lifetime ending later changes nothing.
  net.tick(10.0);
  EXPECT_EQ(net.count(2, ActionKind::kUseFarthestEndpoint), 0);
  EXPECT_TRUE(net.all_waiting());
}

TEST(BoundarySearch, InitiatorThatAlsoFindsAGapResolvesItself) {
  BoundarySearch s(0);
  const PeerPositions peers = {{1, Vec3(2, 0, 1)}};
  auto o = s.initiate(0.0, wall_report(0.0), Vec3(0, 0, 1), peers);
  ASSERT_EQ(o.event, SearchEvent::kInitiated);
  LocalSearchResult r;
  r.found = true;
  r.boundary_point = Vec3(-3, 3, 1);
  o = s.on_local_result(0.2, r, Vec3(0, 0, 1), peers);
  EXPECT_EQ(o.action.kind, ActionKind::kReplanCore);
  o = s.on_core_replanned(0.3, 5);
  ASSERT_TRUE(o.broadcast.has_value());
  EXPECT_DOUBLE_EQ(o.broadcast->resolution_time, 0.3);
  EXPECT_EQ(s.state(), SearchState::kWaiting);
}

struct OrderCase {
  unsigned seed;
  bool duplicate;
  double t0, t4;  // initiation times of drones 0 and 4
};
std::ostream& operator<<(std::ostream& os, const OrderCase& c) {
  return os << "seed=" << c.seed << " duplicate=" << c.duplicate << " t0=" << c.t0 << " t4=" << c.t4;
}
class ConcurrentInitiation : public ::testing::TestWithParam<OrderCase> {};

TEST_P(ConcurrentInitiation, EarliestWinsSameOutcomeForAll) {
  const OrderCase c = GetParam();
  Net net(5, c.seed);
  net.shuffle = true;
  net.duplicate = c.duplicate;
  net.local = only(2, Vec3(4.0, 6.0, 1.0));
  // Both ends of the line see the wall at once; drone 2 in the middle can resolve.
  net.initiate(0, c.t0, wall_report(0.0));
  net.initiate(4, c.t4, wall_report(8.0));
  const SearchKey winner = (SearchKey{c.t0, 0} < SearchKey{c.t4, 4}) ? SearchKey{c.t0, 0} : SearchKey{c.t4, 4};
  net.run(std::max(c.t0, c.t4) + 0.01);
  net.tick(std::max(c.t0, c.t4) + 0.02);
  EXPECT_TRUE(net.all_waiting()) << net.dump();
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(net.fsm[i].last_resolution_key(), winner) << "drone " << i << "\n" << net.dump();
  // Nobody is left stuck: the lifetime passes without an unresolved outcome.
  net.tick(100.0);
  EXPECT_EQ(net.count(0, ActionKind::kUseFarthestEndpoint) + net.count(4, ActionKind::kUseFarthestEndpoint), 0)
      << net.dump();
  EXPECT_TRUE(net.all_waiting());
}

std::vector<OrderCase> order_cases() {
  std::vector<OrderCase> v;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    v.push_back({seed, false, 1.0, 1.0});   // tie: lower id wins
    v.push_back({seed, true, 1.0, 1.0});
    v.push_back({seed, seed % 2 == 0, 1.05, 1.0});  // drone 4 earlier
  }
  return v;
}
INSTANTIATE_TEST_SUITE_P(Orders, ConcurrentInitiation, ::testing::ValuesIn(order_cases()));

class DuplicatedMessages : public ::testing::TestWithParam<unsigned> {};
TEST_P(DuplicatedMessages, EveryEffectHappensOnce) {
  Net net(5, GetParam());
  net.shuffle = true;
  net.duplicate = true;
  net.local = only(0, Vec3(-3.0, 3.0, 1.0));
  net.initiate(2, 1.0, wall_report(4.0));
  net.run(1.1);
  EXPECT_TRUE(net.all_waiting()) << net.dump();
  EXPECT_EQ(net.count(0, ActionKind::kReplanCore), 1) << net.dump();
  for (int i : {1, 2, 3, 4}) EXPECT_EQ(net.count(i, ActionKind::kApplyResolution), 1) << i << "\n" << net.dump();
  for (int i = 0; i < 5; ++i) EXPECT_LE(net.count(i, ActionKind::kSearchLocal), 1) << i << "\n" << net.dump();
}
INSTANTIATE_TEST_SUITE_P(Seeds, DuplicatedMessages, ::testing::Range(1u, 11u));

// Both ends resolved the same search: every drone applies the resolution
// whose core formation::CoreTrack keeps (newer version, then higher issuer),
// whatever the delivery order.
class BothEndsResolved : public ::testing::TestWithParam<bool> {};
TEST_P(BothEndsResolved, AllAgreeOnTheResolutionWhoseCoreWins) {
  int both_seen = 0;
  const Vec3 pb0(-2.0, 3.0, 1.0), pb4(11.0, 3.0, 1.0);
  for (unsigned seed = 1; seed <= 20; ++seed) {
    Net net(5, seed);
    net.shuffle = true;
    net.same_core_version = GetParam();
    net.local = [&](int i, const SearchAction&) {
      LocalSearchResult r;
      if (i == 0 || i == 4) {
        r.found = true;
        r.boundary_point = i == 0 ? pb0 : pb4;
      }
      return std::optional<LocalSearchResult>(r);
    };
    net.initiate(2, 1.0, wall_report(4.0));
    net.run(1.1);
    const bool both = net.count(0, ActionKind::kReplanCore) == 1 && net.count(4, ActionKind::kReplanCore) == 1;
    both_seen += both;
    const Vec3 agreed = net.fsm[2].last_boundary_point();
    if (both) {
      const bool four_wins = net.issued_version[4] != net.issued_version[0]
                                 ? net.issued_version[4] > net.issued_version[0]
                                 : true;  // equal versions: the higher issuer id
      EXPECT_LT((agreed - (four_wins ? pb4 : pb0)).norm(), 1e-12) << "seed=" << seed << "\n" << net.dump();
    }
    for (int i = 0; i < 5; ++i)
      EXPECT_LT((net.fsm[i].last_boundary_point() - agreed).norm(), 1e-12)
          << "seed=" << seed << " drone " << i << "\n" << net.dump();
  }
  EXPECT_GT(both_seen, 0) << "no delivery order made both ends resolve";
}
INSTANTIATE_TEST_SUITE_P(CoreVersions, BothEndsResolved, ::testing::Bool());

TEST(BoundarySearch, NobodyCanResolveEndsUnresolvedWithFarthestEndpoint) {
  BoundarySearchConfig cfg;
  cfg.search_timeout = 2.0;
  Net net(7, 3, cfg);
  net.initiate(3, 1.0, wall_report(6.0));
  net.run(1.1);
  // Chains run to both ends of the line and stop there.
  EXPECT_EQ(net.count_event(0, SearchEvent::kChainEnded), 1) << net.dump();
  EXPECT_EQ(net.count_event(6, SearchEvent::kChainEnded), 1) << net.dump();
  EXPECT_EQ(net.fsm[3].state(), SearchState::kInitiation);
  net.tick(2.9);  // still within the lifetime
  EXPECT_EQ(net.count(3, ActionKind::kUseFarthestEndpoint), 0);
  net.tick(3.01);
  ASSERT_EQ(net.count(3, ActionKind::kUseFarthestEndpoint), 1) << net.dump();
  EXPECT_LT((net.log[3].back().action.endpoint - Vec3(9.0, 3.0, 1.0)).norm(), 1e-12);  // 3 m vs 2 m
  EXPECT_EQ(net.log[3].back().event, SearchEvent::kUnresolved);
  EXPECT_TRUE(net.all_waiting()) << net.dump();
  for (int i : {0, 1, 2, 4, 5, 6}) EXPECT_EQ(net.count(i, ActionKind::kUseFarthestEndpoint), 0);
}

TEST(BoundarySearch, HopsAreBounded) {
  BoundarySearchConfig cfg;
  cfg.max_hops = 2;
  Net net(12, 5, cfg);
  net.initiate(0, 0.0, wall_report(0.0));
  net.run(0.1);
  // 1 initial activation (no drone on the -x side) + 2 forwards.
  EXPECT_EQ(net.sent_activations, 3) << net.dump();
  for (int i = 4; i < 12; ++i) EXPECT_TRUE(net.log[i].empty()) << i;
}

TEST(BoundarySearch, NoPeersSearchesItselfThenUnresolvedAtOnce) {
  BoundarySearch s(0);
  const auto rep = wall_report(0.0);
  const auto o = s.initiate(0.0, rep, Vec3(0, 0, 1), {});
  EXPECT_EQ(o.event, SearchEvent::kInitiated);
  ASSERT_EQ(o.action.kind, ActionKind::kSearchLocal);
  EXPECT_TRUE(o.activations.empty());
  EXPECT_EQ(s.state(), SearchState::kInitiation);
  const auto r = s.on_local_result(0.01, LocalSearchResult{}, Vec3(0, 0, 1), {});
  EXPECT_EQ(r.event, SearchEvent::kUnresolved);
  EXPECT_EQ(r.action.kind, ActionKind::kUseFarthestEndpoint);
  EXPECT_EQ(s.state(), SearchState::kWaiting);
}

TEST(BoundarySearch, NoPeersFindsTheGapItself) {
  BoundarySearch s(0);
  const auto o = s.initiate(0.0, wall_report(0.0), Vec3(0, 0, 1), {});
  ASSERT_EQ(o.action.kind, ActionKind::kSearchLocal);
  LocalSearchResult found;
  found.found = true;
  found.boundary_point = o.action.endpoint + 0.3 * o.action.direction;
  const auto r = s.on_local_result(0.01, found, Vec3(0, 0, 1), {});
  EXPECT_EQ(r.event, SearchEvent::kResolvedLocally);
  EXPECT_EQ(r.action.kind, ActionKind::kReplanCore);
}

// An initiator at the end of the line asks the others along one side and
// searches the other side's end itself.
TEST(BoundarySearch, InitiatorAtTheEndOfTheLineSearchesItsOwnSide) {
  Net net(4, 1);
  net.local = only(0, Vec3(-3.0, 3.0, 1.0));  // the gap is at drone 0's end
  net.initiate(0, 1.0, wall_report(4.0));
  EXPECT_EQ(net.count(0, ActionKind::kSearchLocal), 1) << net.dump();
  net.run(1.1);
  EXPECT_EQ(net.count(0, ActionKind::kReplanCore), 1) << net.dump();
  for (int i : {1, 2, 3}) EXPECT_EQ(net.count(i, ActionKind::kApplyResolution), 1) << i << "\n" << net.dump();
}

TEST(BoundarySearch, DroneThatNeverAnswersCannotDeadlock) {
  Net net(5, 7);
  net.dead[3] = true;                  // drone 3 receives nothing, answers nothing
  net.local = only(4, Vec3(10, 3, 1));  // the resolver sits behind the dead drone
  net.initiate(2, 1.0, wall_report(4.0));
  net.run(1.1);
  EXPECT_EQ(net.fsm[2].state(), SearchState::kInitiation);
  net.tick(1.0 + net.fsm[2].config().search_timeout + 0.01);
  EXPECT_EQ(net.count(2, ActionKind::kUseFarthestEndpoint), 1) << net.dump();
  EXPECT_TRUE(net.all_waiting()) << net.dump();
  // The swarm is free again: a new search later is served (and drone 1's
  // neighbour 0 resolves it this time).
  net.local = only(0, Vec3(-3, 3, 1));
  net.initiate(2, 6.0, wall_report(4.0));
  net.run(6.1);
  EXPECT_EQ(net.fsm[1].last_resolution_key(), (SearchKey{6.0, 2})) << net.dump();
  EXPECT_TRUE(net.all_waiting()) << net.dump();
}

TEST(BoundarySearch, AgentThatNeverAnswersTheLocalSearchIsSkipped) {
  Net net(5, 9);
  net.local = [](int i, const SearchAction&) -> std::optional<LocalSearchResult> {
    if (i == 3) return std::nullopt;  // drone 3's planner never answers
    LocalSearchResult r;
    if (i == 4) {
      r.found = true;
      r.boundary_point = Vec3(10, 3, 1);
    }
    return r;
  };
  net.initiate(2, 1.0, wall_report(4.0));
  net.run(1.1);
  EXPECT_EQ(net.fsm[3].state(), SearchState::kTransition);
  net.tick(1.1 + 0.5 * net.fsm[3].config().local_search_timeout);  // not yet
  EXPECT_EQ(net.count_event(3, SearchEvent::kForwarded), 0);
  net.tick(1.1 + net.fsm[3].config().local_search_timeout);  // accepted at 1.1: time-out now
  EXPECT_EQ(net.count_event(3, SearchEvent::kForwarded), 1) << net.dump();
  EXPECT_EQ(net.fsm[0].last_resolution_key(), (SearchKey{1.0, 2})) << net.dump();
  EXPECT_TRUE(net.all_waiting()) << net.dump();
}

TEST(BoundarySearch, ConflictRulesOnOneDrone) {
  BoundarySearch s(5);
  comm::ActivationMsg a;
  a.sender = 1;
  a.receiver = 5;
  a.initiator = 1;
  a.initiation_time = 2.0;
  a.endpoint1 = Vec3(5, 3, 1);
  a.endpoint2 = Vec3(-5, 3, 1);
  a.search_direction = Vec3(1, 0, 0);
  EXPECT_EQ(s.on_activation(a, 2.1).event, SearchEvent::kAccepted);
  EXPECT_EQ(s.state(), SearchState::kTransition);
  EXPECT_EQ(s.on_activation(a, 2.1).event, SearchEvent::kDuplicate);
  comm::ActivationMsg later = a;
  later.initiator = 2;
  later.sender = 2;
  later.initiation_time = 2.05;
  EXPECT_EQ(s.on_activation(later, 2.1).event, SearchEvent::kRejectedConflict);
  comm::ActivationMsg tie = a;
  tie.initiator = 0;  // same time, lower id: earlier
  tie.sender = 0;
  const auto o = s.on_activation(tie, 2.1);
  EXPECT_EQ(o.event, SearchEvent::kAccepted);
  EXPECT_EQ(o.action.kind, ActionKind::kSearchLocal);
  EXPECT_EQ(s.current_key(), (SearchKey{2.0, 0}));
  // The search that lost is remembered as finished: not picked up again.
  EXPECT_EQ(s.on_activation(a, 2.2).event, SearchEvent::kDuplicate);
  EXPECT_EQ(s.current_key(), (SearchKey{2.0, 0}));
  comm::ActivationMsg other = a;
  other.receiver = 7;
  EXPECT_EQ(s.on_activation(other, 2.2).event, SearchEvent::kNotAddressed);
  comm::ActivationMsg old = a;
  old.initiator = 3;
  old.initiation_time = -10.0;  // long expired
  EXPECT_EQ(s.on_activation(old, 2.2).event, SearchEvent::kStale);
}

TEST(BoundarySearch, ResolutionOrderDoesNotMatter) {
  // E (earlier key) and L (later key, initiated before E's broadcast): E wins.
  // S (later key, initiated after E's broadcast): a successor, it wins.
  comm::BoundaryResolvedMsg e, l, s;
  e.sender = 1;
  e.initiator = 0;
  e.initiation_time = 1.0;
  e.resolution_time = 1.5;
  e.boundary_point = Vec3(1, 0, 0);
  l = e;
  l.sender = 2;
  l.initiator = 3;
  l.initiation_time = 1.2;
  l.resolution_time = 1.4;
  l.boundary_point = Vec3(2, 0, 0);
  s = e;
  s.sender = 4;
  s.initiator = 4;
  s.initiation_time = 2.0;
  s.resolution_time = 2.3;
  s.boundary_point = Vec3(3, 0, 0);
  auto final_after = [](const std::vector<comm::BoundaryResolvedMsg>& seq) {
    BoundarySearch d(9);
    for (const auto& m : seq) d.on_resolved(m, 3.0);
    return d.last_resolution_key();
  };
  EXPECT_EQ(final_after({e, l}), (SearchKey{1.0, 0}));
  EXPECT_EQ(final_after({l, e}), (SearchKey{1.0, 0}));
  EXPECT_EQ(final_after({e, s}), (SearchKey{2.0, 4}));
  EXPECT_EQ(final_after({s, e}), (SearchKey{2.0, 4}));
  BoundarySearch d(9);
  EXPECT_EQ(d.on_resolved(e, 1.6).event, SearchEvent::kApplied);
  EXPECT_EQ(d.on_resolved(e, 1.7).event, SearchEvent::kDuplicate);
  EXPECT_EQ(d.on_resolved(l, 1.7).event, SearchEvent::kSuperseded);
}

TEST(BoundarySearch, NearestAlongUsesTheCone) {
  BoundarySearch s(0);
  const PeerPositions peers = {{1, Vec3(1, 5, 0)}, {2, Vec3(4, 0.5, 0)}, {3, Vec3(-1, 0, 0)}, {0, Vec3(0.1, 0, 0)}};
  EXPECT_EQ(s.nearest_along(Vec3::Zero(), Vec3(1, 0, 0), peers, {-1, -1, -1}), 2);  // 1 is outside 75 deg
  EXPECT_EQ(s.nearest_along(Vec3::Zero(), Vec3(-1, 0, 0), peers, {-1, -1, -1}), 3);
  EXPECT_EQ(s.nearest_along(Vec3::Zero(), Vec3(-1, 0, 0), peers, {3, -1, -1}), -1);
  EXPECT_EQ(s.nearest_along(Vec3::Zero(), Vec3(0, 0, 1), peers, {-1, -1, -1}), -1);  // horizontal only
}

TEST(BoundarySearch, InvalidConfigNamesTheField) {
  BoundarySearchConfig cfg;
  cfg.search_timeout = 0.0;
  try {
    BoundarySearch s(0, cfg);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "BoundarySearchConfig.search_timeout");
  }
  cfg = {};
  cfg.direction_cone_deg = 120.0;
  EXPECT_THROW(BoundarySearch(0, cfg), ConfigError);
  EXPECT_THROW(BoundarySearch(-1), ConfigError);
  EXPECT_STREQ(to_string(SearchState::kTransition), "transition");
  EXPECT_STREQ(to_string(ActionKind::kUseFarthestEndpoint), "use_farthest_endpoint");
}

TEST(BoundarySearch, ForwardsAlongTheNewPrincipalDirection) {
  BoundarySearch s(5);
  comm::ActivationMsg a;
  a.sender = 1;
  a.receiver = 5;
  a.initiator = 1;
  a.initiation_time = 0.0;
  a.collision_point = Vec3(0, 3, 1);
  a.endpoint1 = Vec3(4, 3, 1);
  a.endpoint2 = Vec3(-4, 3, 1);
  a.search_direction = Vec3(1, 0, 0);
  ASSERT_EQ(s.on_activation(a, 0.1).event, SearchEvent::kAccepted);
  // The wall bends here: this drone's own frontiers point along (1, -1) (given as (-1, 1)).
  LocalSearchResult r;
  r.principal_direction = Vec3(-1, 1, 0);
  r.endpoint = Vec3(7, 0, 1);
  r.has_endpoint = true;
  const PeerPositions peers = {{1, Vec3(0, 0, 1)}, {6, Vec3(7, -3, 1)}, {7, Vec3(6, 3, 1)}, {8, Vec3(2, 2, 1)}};
  const auto o = s.on_local_result(0.2, r, Vec3(5, 0, 1), peers);
  ASSERT_EQ(o.event, SearchEvent::kForwarded);
  ASSERT_EQ(o.activations.size(), 1u);
  EXPECT_EQ(o.activations[0].receiver, 6);
  EXPECT_EQ(o.activations[0].hops, 1u);
  EXPECT_GT(o.activations[0].search_direction.x(), 0.0);
  EXPECT_LT(o.activations[0].search_direction.y(), 0.0);
  EXPECT_LT((o.activations[0].endpoint1 - Vec3(7, 0, 1)).norm(), 1e-12);  // the updated endpoint travels on
  EXPECT_EQ(s.state(), SearchState::kTransition);
  // Stays busy with the search until its lifetime ends.
  EXPECT_EQ(s.tick(2.9, Vec3(5, 0, 1), peers).event, SearchEvent::kNone);
  EXPECT_EQ(s.tick(3.1, Vec3(5, 0, 1), peers).event, SearchEvent::kTimedOut);
  EXPECT_EQ(s.state(), SearchState::kWaiting);
}
