#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "vcore/comm/validate.hpp"
#include "vcore/core/error.hpp"

using namespace vcore;
using namespace vcore::comm;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

ValidationLimits limits4() {
  ValidationLimits l;
  l.num_drones = 4;
  return l;
}

SplineData good_spline(int n = 10, int degree = 3) {
  SplineData s;
  s.degree = degree;
  s.knot_span = 0.25;
  s.start_time = 12.5;
  s.control_points.resize(3, n);
  for (int i = 0; i < n; ++i) s.control_points.col(i) = Vec3(0.5 * i, -1.0 + 0.1 * i, 1.5);
  return s;
}

TrajectoryMsg good_traj() { return TrajectoryMsg{1, 7, good_spline()}; }

ActivationMsg good_activation() {
  ActivationMsg a;
  a.sender = 0;
  a.receiver = 2;
  a.initiator = 0;
  a.initiation_time = 3.0;
  a.collision_point = Vec3(5, 0, 1);
  a.endpoint1 = Vec3(5, -3, 1);
  a.endpoint2 = Vec3(5, 3, 1);
  a.search_direction = Vec3(0, 1, 0);
  a.hops = 1;
  return a;
}

BoundaryResolvedMsg good_resolved() {
  BoundaryResolvedMsg b;
  b.sender = 3;
  b.initiator = 0;
  b.initiation_time = 3.0;
  b.collision_point = Vec3(5, 0, 1);
  b.boundary_point = Vec3(5, 4, 1);
  b.core_guide_point = Vec3(5, 5, 1);
  b.core_version = 4;
  return b;
}

StateMsg good_state() {
  StateMsg s;
  s.sender = 2;
  s.time = 1.0;
  s.state.position = Vec3(1, 2, 3);
  s.state.velocity = Vec3(1, 0, 0);
  s.status = 1;
  return s;
}

}  // namespace

TEST(Validate, GoodMessagesOfEveryKindPass) {
  const auto l = limits4();
  EXPECT_EQ(validate(Message(good_traj()), l), Rejection::kNone);
  EXPECT_EQ(validate(Message(CoreTrajectoryMsg{2, 3, good_spline()}), l), Rejection::kNone);
  EXPECT_EQ(validate(Message(good_activation()), l), Rejection::kNone);
  EXPECT_EQ(validate(Message(good_resolved()), l), Rejection::kNone);
  EXPECT_EQ(validate(Message(good_state()), l), Rejection::kNone);
}

TEST(Validate, UnknownSenderOfEveryKind) {
  const auto l = limits4();
  for (DroneId bad : {-1, 4, 1000, std::numeric_limits<int>::min()}) {
    SCOPED_TRACE("sender " + std::to_string(bad));
    auto t = good_traj();
    t.sender = bad;
    EXPECT_EQ(validate(Message(t), l), Rejection::kUnknownSender);
    EXPECT_EQ(validate(Message(CoreTrajectoryMsg{bad, 0, good_spline()}), l), Rejection::kUnknownSender);
    auto a = good_activation();
    a.sender = bad;
    EXPECT_EQ(validate(Message(a), l), Rejection::kUnknownSender);
    auto b = good_resolved();
    b.sender = bad;
    EXPECT_EQ(validate(Message(b), l), Rejection::kUnknownSender);
    auto s = good_state();
    s.sender = bad;
    EXPECT_EQ(validate(Message(s), l), Rejection::kUnknownSender);
  }
}

// A NaN or inf in any single coordinate of any control point is refused.
TEST(Validate, NonFiniteAnywhereInSpline) {
  const auto l = limits4();
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int i = 0; i < 10; ++i) {
      for (int r = 0; r < 3; ++r) {
        auto t = good_traj();
        t.spline.control_points(r, i) = bad;
        EXPECT_EQ(validate(Message(t), l), Rejection::kNonFinite) << "row " << r << " col " << i << " value " << bad;
      }
    }
    auto t = good_traj();
    t.spline.knot_span = bad;
    EXPECT_EQ(validate(Message(t), l), Rejection::kNonFinite);
    t = good_traj();
    t.spline.start_time = bad;
    EXPECT_EQ(validate(Message(t), l), Rejection::kNonFinite);
  }
}

TEST(Validate, DegreeSizeKnotSpanRange) {
  const auto l = limits4();
  auto t = good_traj();
  t.spline.degree = 0;
  EXPECT_EQ(validate(Message(t), l), Rejection::kBadDegree);
  t.spline.degree = 8;
  EXPECT_EQ(validate(Message(t), l), Rejection::kBadDegree);
  t.spline.degree = 7;  // 10 control points >= 8
  EXPECT_EQ(validate(Message(t), l), Rejection::kNone);
  // Size: exactly degree + 1 is the smallest valid spline.
  EXPECT_EQ(validate(Message(TrajectoryMsg{0, 0, good_spline(4, 3)}), l), Rejection::kNone);
  EXPECT_EQ(validate(Message(TrajectoryMsg{0, 0, good_spline(3, 3)}), l), Rejection::kBadSize);
  EXPECT_EQ(validate(Message(TrajectoryMsg{0, 0, good_spline(0, 3)}), l), Rejection::kBadSize);
  EXPECT_EQ(validate(Message(TrajectoryMsg{0, 0, good_spline(1000, 3)}), l), Rejection::kNone);
  EXPECT_EQ(validate(Message(TrajectoryMsg{0, 0, good_spline(1001, 3)}), l), Rejection::kBadSize);
  for (double dt : {0.0, -0.1, 10.0001}) {
    t = good_traj();
    t.spline.knot_span = dt;
    EXPECT_EQ(validate(Message(t), l), Rejection::kBadKnotSpan) << "dt " << dt;
  }
  t = good_traj();
  t.spline.control_points(2, 5) = 1e5 + 1;
  EXPECT_EQ(validate(Message(t), l), Rejection::kOutOfRange);
  t = good_traj();
  t.spline.start_time = -2e10;
  EXPECT_EQ(validate(Message(t), l), Rejection::kOutOfRange);
}

TEST(Validate, ActivationRules) {
  const auto l = limits4();
  auto a = good_activation();
  a.receiver = kBroadcast;
  EXPECT_EQ(validate(Message(a), l), Rejection::kNone);
  for (DroneId r : {0 /*self*/, 4, -2}) {
    a = good_activation();
    a.receiver = r;
    EXPECT_EQ(validate(Message(a), l), Rejection::kBadReceiver) << "receiver " << r;
  }
  a = good_activation();
  a.initiator = 9;
  EXPECT_EQ(validate(Message(a), l), Rejection::kBadInitiator);
  a = good_activation();
  a.endpoint2.y() = kNaN;
  EXPECT_EQ(validate(Message(a), l), Rejection::kNonFinite);
  a = good_activation();
  a.search_direction = Vec3(0, 2, 0);
  EXPECT_EQ(validate(Message(a), l), Rejection::kBadDirection);
  a.search_direction = Vec3::Zero();
  EXPECT_EQ(validate(Message(a), l), Rejection::kBadDirection);
  a = good_activation();
  a.hops = 4;
  EXPECT_EQ(validate(Message(a), l), Rejection::kNone);
  a.hops = 5;
  EXPECT_EQ(validate(Message(a), l), Rejection::kBadHops);
}

TEST(Validate, ResolvedAndStateRules) {
  const auto l = limits4();
  auto b = good_resolved();
  b.initiator = -1;
  EXPECT_EQ(validate(Message(b), l), Rejection::kBadInitiator);
  b = good_resolved();
  b.core_guide_point.x() = kInf;
  EXPECT_EQ(validate(Message(b), l), Rejection::kNonFinite);
  b = good_resolved();
  b.boundary_point.z() = -2e5;
  EXPECT_EQ(validate(Message(b), l), Rejection::kOutOfRange);
  auto s = good_state();
  s.state.acceleration.x() = kNaN;
  EXPECT_EQ(validate(Message(s), l), Rejection::kNonFinite);
  s = good_state();
  s.state.velocity.y() = 1e4;
  EXPECT_EQ(validate(Message(s), l), Rejection::kOutOfRange);
}

// The delivery fields: stamps, the trajectory's core key, the core's
// issuer and receiver (a relay is addressed to one known drone).
TEST(Validate, StampsCoreKeysIssuersReceivers) {
  const auto l = limits4();
  auto t = good_traj();
  t.stamp = 13.0;
  t.core_version = 3;
  t.core_issuer = 2;
  EXPECT_EQ(validate(Message(t), l), Rejection::kNone);
  t.core_issuer = -1;  // none: a baseline, or a drone waiting for its core
  EXPECT_EQ(validate(Message(t), l), Rejection::kNone);
  t.core_issuer = 4;
  EXPECT_EQ(validate(Message(t), l), Rejection::kBadInitiator);
  t.core_issuer = -2;
  EXPECT_EQ(validate(Message(t), l), Rejection::kBadInitiator);
  t = good_traj();
  t.stamp = kNaN;
  EXPECT_EQ(validate(Message(t), l), Rejection::kNonFinite);
  t.stamp = 2e10;
  EXPECT_EQ(validate(Message(t), l), Rejection::kOutOfRange);

  CoreTrajectoryMsg c{1, 2, good_spline()};
  EXPECT_EQ(validate(Message(c), l), Rejection::kNone);
  c.issuer = 3;
  c.receiver = 2;  // a relay of drone 3's core from drone 1 to drone 2
  EXPECT_EQ(validate(Message(c), l), Rejection::kNone);
  EXPECT_EQ(issuer_of(c), 3);
  EXPECT_EQ(receiver_of(Message(c)), 2);
  c.receiver = 1;  // to itself
  EXPECT_EQ(validate(Message(c), l), Rejection::kBadReceiver);
  c.receiver = 7;
  EXPECT_EQ(validate(Message(c), l), Rejection::kBadReceiver);
  c.receiver = kBroadcast;
  c.issuer = 9;
  EXPECT_EQ(validate(Message(c), l), Rejection::kBadInitiator);
  c.issuer = -1;
  EXPECT_EQ(issuer_of(c), 1);
  c.stamp = kInf;
  EXPECT_EQ(validate(Message(c), l), Rejection::kNonFinite);
  EXPECT_STREQ(to_string(Rejection::kStale), "stale");
}

TEST(Validate, CheckLimitsNamesTheField) {
  ValidationLimits l;
  l.num_drones = 0;
  try {
    check_limits(l);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "ValidationLimits.num_drones");
  }
  l = limits4();
  l.max_knot_span = kNaN;
  EXPECT_THROW(check_limits(l), ConfigError);
  l = limits4();
  l.max_hops = -1;
  EXPECT_THROW(check_limits(l), ConfigError);
  EXPECT_NO_THROW(check_limits(limits4()));
}

TEST(Validate, NamesAreDistinct) {
  for (std::size_t i = 0; i < kNumRejections; ++i)
    for (std::size_t j = i + 1; j < kNumRejections; ++j)
      EXPECT_STRNE(to_string(static_cast<Rejection>(i)), to_string(static_cast<Rejection>(j)));
  EXPECT_STREQ(to_string(Rejection::kNonFinite), "non_finite");
  EXPECT_STREQ(to_string(static_cast<Rejection>(kNumRejections)), "?");
  // MessageKind names agree with kind_of().
  const Message all[] = {good_traj(), CoreTrajectoryMsg{}, good_activation(), good_resolved(), good_state()};
  for (const auto& m : all) EXPECT_STREQ(to_string(message_kind(m)), kind_of(m));
}

// Law: for a random mix of good and corrupted messages, the stats add up
// and agree with validate() one by one.
TEST(MessageStats, CountsAddUp) {
  const std::uint32_t seed = 20261214;
  std::mt19937 rng(seed);
  const auto l = limits4();
  MessageStats stats;
  std::uint64_t acc = 0, ref = 0, nan_count = 0, trajectory_accepted = 0;
  for (int i = 0; i < 500; ++i) {
    auto t = good_traj();
    const int what = std::uniform_int_distribution<int>(0, 3)(rng);
    if (what == 1) t.spline.control_points(0, 3) = kNaN;
    if (what == 2) t.sender = 17;
    Message m = t;
    if (what == 3) m = good_state();
    const Rejection r = stats.check(m, l);
    EXPECT_EQ(r, validate(m, l));
    (r == Rejection::kNone ? acc : ref)++;
    if (r == Rejection::kNonFinite) ++nan_count;
    if (r == Rejection::kNone && what != 3) ++trajectory_accepted;
  }
  EXPECT_EQ(stats.total_accepted(), acc) << "seed " << seed;
  EXPECT_EQ(stats.total_refused(), ref) << "seed " << seed;
  EXPECT_EQ(stats.refused(Rejection::kNonFinite), nan_count);
  EXPECT_EQ(stats.refused(MessageKind::kTrajectory, Rejection::kNonFinite), nan_count);
  EXPECT_EQ(stats.accepted(MessageKind::kTrajectory), trajectory_accepted);
  EXPECT_EQ(stats.refused(MessageKind::kState), 0u);
  EXPECT_EQ(stats.refused(MessageKind::kTrajectory, Rejection::kNone), 0u);
  EXPECT_GT(nan_count, 0u);
  MessageStats twice = stats;
  twice.merge(stats);
  EXPECT_EQ(twice.total_accepted(), 2 * acc);
  EXPECT_EQ(twice.total_refused(), 2 * ref);
  std::ostringstream os;
  os << stats;
  EXPECT_NE(os.str().find("refused non_finite"), std::string::npos) << os.str();
  stats.reset();
  EXPECT_EQ(stats.total_accepted() + stats.total_refused(), 0u);
}
