// DdsTransport over Cyclone DDS, pinned to loopback (CYCLONEDDS_URI set
// before any participant), one domain id per test (150 ..), bounded waits.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <thread>

#include "vcore/core/error.hpp"
#include "vcore/dds/dds_transport.hpp"

using namespace vcore;
using namespace vcore::comm;
using vcore::dds::DdsConfig;
using vcore::dds::DdsTransport;

namespace {

constexpr auto kTimeout = std::chrono::seconds(10);

void pin_loopback() { ASSERT_EQ(setenv("CYCLONEDDS_URI", vcore::dds::kLoopbackConfig, 1), 0); }

DdsConfig config(int domain, DroneId self) {
  DdsConfig c;
  c.domain_id = domain;
  c.self_id = self;
  c.limits.num_drones = 4;
  return c;
}

// Polls `until` every millisecond, at most kTimeout. Returns its last value.
bool wait_for(const std::function<bool()>& until) {
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (until()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return until();
}

bool all_matched(const DdsTransport& a) {
  for (std::size_t k = 0; k < kNumMessageKinds; ++k)
    if (a.matched_readers(static_cast<MessageKind>(k)) < 1 || a.matched_writers(static_cast<MessageKind>(k)) < 1)
      return false;
  return true;
}

Vec3 random_vec(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  return Vec3(u(rng), u(rng), u(rng));
}

SplineData random_spline(std::mt19937& rng, int n) {
  SplineData s;
  s.degree = 3;
  s.knot_span = 0.1 + std::uniform_real_distribution<double>(0.0, 0.5)(rng);
  s.start_time = std::uniform_real_distribution<double>(0.0, 1e4)(rng);
  s.control_points.resize(3, n);
  for (int i = 0; i < n; ++i) s.control_points.col(i) = random_vec(rng);
  return s;
}

bool same(const SplineData& a, const SplineData& b) {
  return a.degree == b.degree && a.knot_span == b.knot_span && a.start_time == b.start_time &&
         a.control_points.cols() == b.control_points.cols() && a.control_points == b.control_points;
}

TrajectoryMsg traj(DroneId sender, std::uint32_t seq, std::mt19937& rng) {
  return TrajectoryMsg{sender, seq, random_spline(rng, 30)};
}

}  // namespace

// Every kind goes from A to B; every value arrives bit for bit.
TEST(DdsTransport, EveryKindRoundTripsExactly) {
  pin_loopback();
  const std::uint32_t seed = 61501;
  std::mt19937 rng(seed);
  DdsTransport a(config(150, 0)), b(config(150, 1));
  ASSERT_TRUE(wait_for([&] { return all_matched(a) && all_matched(b); })) << "discovery did not complete";

  const TrajectoryMsg t = traj(0, 42, rng);
  const CoreTrajectoryMsg c{0, 7, random_spline(rng, 12)};
  ActivationMsg act;
  act.sender = 0;
  act.receiver = 1;
  act.initiator = 3;
  act.initiation_time = 17.25;
  act.collision_point = random_vec(rng);
  act.endpoint1 = random_vec(rng);
  act.endpoint2 = random_vec(rng);
  act.search_direction = random_vec(rng).normalized();
  act.hops = 2;
  BoundaryResolvedMsg res;
  res.sender = 0;
  res.initiator = 2;
  res.initiation_time = 18.5;
  res.collision_point = random_vec(rng);
  res.boundary_point = random_vec(rng);
  res.core_guide_point = random_vec(rng);
  res.core_version = 8;
  res.resolution_time = 19.25;
  StateMsg st;
  st.sender = 0;
  st.time = 19.125;
  st.state.position = random_vec(rng);
  st.state.velocity = random_vec(rng) / 10.0;
  st.state.acceleration = random_vec(rng) / 10.0;
  st.status = 3;
  for (const Message& m : {Message(t), Message(c), Message(act), Message(res), Message(st)}) a.publish(m);
  EXPECT_EQ(a.counters().published, 5u);
  EXPECT_EQ(a.counters().publish_failures, 0u);

  std::map<MessageKind, Message> got;
  std::vector<Message> in;
  ASSERT_TRUE(wait_for([&] {
    in.clear();
    b.receive(in);
    for (auto& m : in) got[message_kind(m)] = m;
    return got.size() == kNumMessageKinds;
  })) << "received " << got.size() << " kinds; seed " << seed << "\n" << b.stats();

  const auto& t2 = std::get<TrajectoryMsg>(got[MessageKind::kTrajectory]);
  EXPECT_EQ(t2.sender, 0);
  EXPECT_EQ(t2.sequence, 42u);
  EXPECT_TRUE(same(t2.spline, t.spline)) << "seed " << seed;
  const auto& c2 = std::get<CoreTrajectoryMsg>(got[MessageKind::kCore]);
  EXPECT_EQ(c2.version, 7u);
  EXPECT_TRUE(same(c2.spline, c.spline)) << "seed " << seed;
  const auto& a2 = std::get<ActivationMsg>(got[MessageKind::kActivation]);
  EXPECT_EQ(a2.receiver, 1);
  EXPECT_EQ(a2.initiator, 3);
  EXPECT_EQ(a2.initiation_time, act.initiation_time);
  EXPECT_EQ(a2.collision_point, act.collision_point);
  EXPECT_EQ(a2.endpoint1, act.endpoint1);
  EXPECT_EQ(a2.endpoint2, act.endpoint2);
  EXPECT_EQ(a2.search_direction, act.search_direction);
  EXPECT_EQ(a2.hops, 2u);
  const auto& r2 = std::get<BoundaryResolvedMsg>(got[MessageKind::kResolved]);
  EXPECT_EQ(r2.initiator, 2);
  EXPECT_EQ(r2.initiation_time, res.initiation_time);
  EXPECT_EQ(r2.collision_point, res.collision_point);
  EXPECT_EQ(r2.boundary_point, res.boundary_point);
  EXPECT_EQ(r2.core_guide_point, res.core_guide_point);
  EXPECT_EQ(r2.core_version, 8u);
  EXPECT_EQ(r2.resolution_time, 19.25);
  const auto& s2 = std::get<StateMsg>(got[MessageKind::kState]);
  EXPECT_EQ(s2.time, st.time);
  EXPECT_EQ(s2.state.position, st.state.position);
  EXPECT_EQ(s2.state.velocity, st.state.velocity);
  EXPECT_EQ(s2.state.acceleration, st.state.acceleration);
  EXPECT_EQ(s2.status, 3);
  EXPECT_EQ(b.stats().total_accepted(), 5u);
  EXPECT_EQ(b.stats().total_refused(), 0u);
  // A never hears itself.
  in.clear();
  EXPECT_EQ(a.receive(in), 0u);
}

// Refused messages are counted by reason and never delivered; samples
// carrying our own id and activations addressed elsewhere are dropped.
TEST(DdsTransport, RefusedAreCountedNotDelivered) {
  pin_loopback();
  std::mt19937 rng(61502);
  DdsTransport a(config(151, 0)), b(config(151, 1));
  ASSERT_TRUE(wait_for([&] { return all_matched(a) && all_matched(b); })) << "discovery did not complete";
  std::vector<Message> in;
  auto drain_until = [&](const std::function<bool()>& cond) {
    return wait_for([&] {
      b.receive(in);
      return cond();
    });
  };

  TrajectoryMsg bad = traj(0, 1, rng);
  bad.spline.control_points(1, 17) = std::numeric_limits<double>::quiet_NaN();
  a.publish(bad);
  ASSERT_TRUE(drain_until([&] { return b.stats().refused(MessageKind::kTrajectory, Rejection::kNonFinite) == 1; }))
      << b.stats();
  EXPECT_TRUE(in.empty());

  a.publish(traj(9, 1, rng));  // unknown sender (num_drones = 4)
  ASSERT_TRUE(drain_until([&] { return b.stats().refused(Rejection::kUnknownSender) == 1; })) << b.stats();
  EXPECT_TRUE(in.empty());

  CoreTrajectoryMsg few{0, 1, random_spline(rng, 3)};  // 3 control points < degree + 1
  a.publish(few);
  ASSERT_TRUE(drain_until([&] { return b.stats().refused(MessageKind::kCore, Rejection::kBadSize) == 1; }))
      << b.stats();
  EXPECT_TRUE(in.empty());

  ActivationMsg elsewhere;
  elsewhere.sender = 0;
  elsewhere.receiver = 2;
  elsewhere.search_direction = Vec3::UnitX();
  a.publish(elsewhere);
  ASSERT_TRUE(drain_until([&] { return b.counters().not_addressed == 1; }));
  EXPECT_TRUE(in.empty());

  StateMsg mine;  // carries B's own id
  mine.sender = 1;
  a.publish(mine);
  ASSERT_TRUE(drain_until([&] { return b.counters().own_ignored == 1; }));
  EXPECT_TRUE(in.empty());

  a.publish(traj(0, 2, rng));
  ASSERT_TRUE(drain_until([&] { return !in.empty(); }));
  ASSERT_EQ(in.size(), 1u);
  EXPECT_EQ(std::get<TrajectoryMsg>(in[0]).sequence, 2u);
  EXPECT_EQ(b.stats().total_refused(), 3u);
  EXPECT_EQ(b.stats().accepted(MessageKind::kTrajectory), 1u);
}

// A drone that joins late gets the latest trajectory of every drone and the
// current core (transient-local, keep-last 1), but no stale activation
// (volatile).
TEST(DdsTransport, LateJoinerGetsLatestTrajectoryOfEachDrone) {
  pin_loopback();
  std::mt19937 rng(61503);
  DdsTransport d0(config(152, 0)), d1(config(152, 1));
  std::map<DroneId, TrajectoryMsg> last;
  for (std::uint32_t seq = 1; seq <= 5; ++seq) {
    for (DdsTransport* d : {&d0, &d1}) {
      TrajectoryMsg t = traj(d->config().self_id, seq, rng);
      d->publish(t);
      last[t.sender] = t;
    }
  }
  const CoreTrajectoryMsg core{0, 3, random_spline(rng, 8)};
  d0.publish(core);
  ActivationMsg stale;
  stale.sender = 0;
  stale.receiver = 2;
  stale.initiator = 0;
  stale.search_direction = Vec3::UnitY();
  stale.hops = 1;
  d0.publish(stale);

  DdsTransport late(config(152, 2));
  std::vector<Message> in;
  std::map<DroneId, std::vector<std::uint32_t>> seqs;
  int cores = 0;
  ASSERT_TRUE(wait_for([&] {
    in.clear();
    late.receive(in);
    for (const auto& m : in) {
      if (const auto* t = std::get_if<TrajectoryMsg>(&m)) {
        seqs[t->sender].push_back(t->sequence);
        EXPECT_TRUE(same(t->spline, last[t->sender].spline));
      }
      if (const auto* c = std::get_if<CoreTrajectoryMsg>(&m)) {
        ++cores;
        EXPECT_EQ(c->version, 3u);
        EXPECT_TRUE(same(c->spline, core.spline));
      }
      EXPECT_FALSE(std::holds_alternative<ActivationMsg>(m)) << "stale activation replayed";
    }
    return seqs.size() == 2 && cores == 1;
  })) << "late joiner got trajectories of " << seqs.size() << " drones, " << cores << " cores";
  for (const auto& [id, s] : seqs) EXPECT_EQ(s, std::vector<std::uint32_t>{5}) << "drone " << id;

  // A fresh activation arrives; the stale one (hops 1) never did.
  ASSERT_TRUE(wait_for([&] { return d0.matched_readers(MessageKind::kActivation) >= 2; }));
  ActivationMsg fresh = stale;
  fresh.hops = 2;
  d0.publish(fresh);
  std::vector<std::uint32_t> hops;
  ASSERT_TRUE(wait_for([&] {
    in.clear();
    late.receive(in);
    for (const auto& m : in)
      if (const auto* a = std::get_if<ActivationMsg>(&m)) hops.push_back(a->hops);
    return !hops.empty();
  }));
  EXPECT_EQ(hops, std::vector<std::uint32_t>{2});
}

// A monitor (negative self id) sees every activation, whoever it is for.
TEST(DdsTransport, MonitorSeesAddressedActivations) {
  pin_loopback();
  DdsTransport a(config(153, 0)), monitor(config(153, -1));
  ASSERT_TRUE(wait_for([&] { return a.matched_readers(MessageKind::kActivation) >= 1; }));
  ActivationMsg act;
  act.sender = 0;
  act.receiver = 3;
  act.initiator = 0;
  act.search_direction = Vec3::UnitZ();
  a.publish(act);
  std::vector<Message> in;
  ASSERT_TRUE(wait_for([&] {
    monitor.receive(in);
    return !in.empty();
  }));
  EXPECT_EQ(std::get<ActivationMsg>(in[0]).receiver, 3);
  EXPECT_EQ(monitor.counters().not_addressed, 0u);
}

TEST(DdsTransport, BadConfigNamesTheField) {
  DdsConfig c = config(154, 0);
  c.domain_id = 300;
  try {
    DdsTransport t(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "DdsConfig.domain_id");
  }
  c = config(154, 0);
  c.limits.num_drones = 0;
  EXPECT_THROW(DdsTransport{c}, ConfigError);
  c = config(154, 0);
  c.activation.depth = -1;
  EXPECT_THROW(DdsTransport{c}, ConfigError);
  EXPECT_STREQ(vcore::dds::type_name(MessageKind::kTrajectory), "vcore_msgs::msg::dds_::Trajectory_");
  EXPECT_EQ(vcore::dds::topic_name("rt/vcore/", MessageKind::kResolved), "rt/vcore/resolved");
}

// The loopback XML can also be given in the config instead of the environment.
TEST(DdsTransport, ConfigXmlCreatesTheDomain) {
  unsetenv("CYCLONEDDS_URI");
  DdsConfig ca = config(155, 0), cb = config(155, 1);
  ca.cyclone_config = cb.cyclone_config = vcore::dds::kLoopbackConfig;
  DdsTransport a(ca), b(cb);
  ASSERT_TRUE(wait_for([&] { return a.matched_readers(MessageKind::kState) >= 1; }));
  StateMsg s;
  s.sender = 0;
  s.time = 4.5;
  std::vector<Message> in;
  // Best-effort: resend until one arrives.
  ASSERT_TRUE(wait_for([&] {
    a.publish(s);
    b.receive(in);
    return !in.empty();
  }));
  EXPECT_EQ(std::get<StateMsg>(in[0]).time, 4.5);
}
