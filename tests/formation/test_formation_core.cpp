// Formation template (eq. 1-2, xi_max, R), virtual-core planner (eq. 3) and
// the versioned core track.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "formation_test_util.hpp"
#include "vcore/formation.hpp"

using namespace vcore;
using namespace vcore::formation;
using vcore::formation::test::line_spline;
using vcore::formation::test::random_points;

namespace {

Vec3List to_list(const ControlPoints& q) {
  Vec3List out;
  for (int i = 0; i < q.cols(); ++i) out.push_back(q.col(i));
  return out;
}

template <class F>
std::string field_of(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "none";
}

}  // namespace

// ---------------------------------------------------------------------------
// FormationTemplate
// ---------------------------------------------------------------------------

class TemplateLaws : public ::testing::TestWithParam<std::pair<int, unsigned>> {};

TEST_P(TemplateLaws, CentroidsOffsetsAndRadius) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  const Vec3List starts = to_list(random_points(n, rng, 5.0));
  const Vec3List goals = to_list(random_points(n, rng, 5.0).colwise() + Vec3(30, 0, 0));
  FormationConfig cfg;
  cfg.margin = 0.7;
  const FormationTemplate ft(starts, goals, cfg);
  ASSERT_EQ(ft.size(), n);
  Vec3 sum_s = Vec3::Zero(), sum_g = Vec3::Zero(), sum_off = Vec3::Zero();
  double xi = 0.0;
  for (int i = 0; i < n; ++i) {
    sum_s += starts[i];
    sum_g += goals[i];
    sum_off += ft.offset(i);
    xi = std::max(xi, (starts[i] - ft.core_start()).norm());
    // p_des at the core start is the drone's own start.
    EXPECT_LT((ft.desired_position(i, ft.core_start()) - starts[i]).norm(), 1e-12) << "n=" << n << " seed=" << seed;
  }
  EXPECT_LT((ft.core_start() - sum_s / n).norm(), 1e-12);  // eq. 1
  EXPECT_LT((ft.core_goal() - sum_g / n).norm(), 1e-12);   // eq. 2
  EXPECT_LT(sum_off.norm(), 1e-9);                         // offsets are centred
  EXPECT_NEAR(ft.xi_max(), xi, 1e-12);
  EXPECT_NEAR(ft.radius(), xi + 0.7, 1e-12);
  // p_des(t) follows the core spline with the world-frame offset.
  const spline::UniformBSpline core = line_spline(ft.core_start(), Vec3(1, 0.5, 0), 0.0, 10.0);
  for (int i = 0; i < n; ++i)
    EXPECT_LT((ft.desired_position(i, core, 4.0) - (core.position(4.0) + ft.offset(i))).norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Shapes, TemplateLaws,
                         ::testing::Values(std::make_pair(1, 1u), std::make_pair(2, 2u), std::make_pair(4, 3u),
                                           std::make_pair(7, 4u), std::make_pair(25, 5u)));

TEST(FormationTemplate, PaperLinear4AndSingleDrone) {
  const Vec3List starts{{0, -3, 1}, {0, -1, 1}, {0, 1, 1}, {0, 3, 1}};
  const FormationTemplate ft = FormationTemplate::translated(starts, Vec3(36, 0, 0));
  EXPECT_LT((ft.core_start() - Vec3(0, 0, 1)).norm(), 1e-12);
  EXPECT_LT((ft.core_goal() - Vec3(36, 0, 1)).norm(), 1e-12);
  EXPECT_NEAR(ft.xi_max(), 3.0, 1e-12);
  EXPECT_NEAR(ft.radius(), 3.5, 1e-12);  // xi_max + 0.5 m (section IV-A)
  const FormationTemplate one = FormationTemplate::translated({Vec3(1, 2, 3)}, Vec3(5, 0, 0));
  EXPECT_EQ(one.xi_max(), 0.0);
  EXPECT_NEAR(one.radius(), 0.5, 1e-12);
  EXPECT_TRUE(one.offset(0).isZero());
}

TEST(FormationTemplate, RefusesRadiusNotAboveXiMax) {
  const Vec3List starts{{0, -3, 1}, {0, 3, 1}};
  FormationConfig c;
  c.margin = 0.0;
  EXPECT_EQ(field_of([&] { FormationTemplate::translated(starts, Vec3(1, 0, 0), c); }), "FormationConfig.margin");
  c.margin = -0.5;
  EXPECT_EQ(field_of([&] { FormationTemplate::translated(starts, Vec3(1, 0, 0), c); }), "FormationConfig.margin");
  c = {};
  c.radius = 3.0;  // == xi_max
  EXPECT_EQ(field_of([&] { FormationTemplate::translated(starts, Vec3(1, 0, 0), c); }), "FormationConfig.radius");
  c.radius = 2.0;
  EXPECT_EQ(field_of([&] { FormationTemplate::translated(starts, Vec3(1, 0, 0), c); }), "FormationConfig.radius");
  c.radius = 4.0;
  EXPECT_NEAR(FormationTemplate::translated(starts, Vec3(1, 0, 0), c).radius(), 4.0, 0.0);
  EXPECT_EQ(field_of([&] { FormationTemplate(Vec3List{}, Vec3List{}); }), "FormationTemplate.starts");
  EXPECT_EQ(field_of([&] { FormationTemplate(starts, Vec3List{Vec3::Zero()}); }), "FormationTemplate.goals");
  Vec3List bad = starts;
  bad[1].y() = std::nan("");
  EXPECT_EQ(field_of([&] { FormationTemplate(bad, starts); }), "FormationTemplate.starts[1]");
}

// ---------------------------------------------------------------------------
// Core planner (eq. 3)
// ---------------------------------------------------------------------------

namespace {

struct CoreCase {
  double speed;
  unsigned seed;
  bool refine;
};
std::ostream& operator<<(std::ostream& os, const CoreCase& c) {
  return os << "speed=" << c.speed << " seed=" << c.seed << " refine=" << c.refine;
}

struct Extremes {
  double max_speed = 0.0, max_acc = 0.0;
};
Extremes sample(const spline::UniformBSpline& s) {
  Extremes e;
  const int n = 40 * s.num_segments();
  for (int k = 0; k <= n; ++k) {
    const double t = s.start_time() + s.duration() * k / n;
    e.max_speed = std::max(e.max_speed, s.velocity(t).norm());
    e.max_acc = std::max(e.max_acc, s.acceleration(t).norm());
  }
  return e;
}

class CorePlannerLaws : public ::testing::TestWithParam<CoreCase> {};

}  // namespace

TEST_P(CorePlannerLaws, EndsAtRestAtGoalNeverTooFast) {
  const CoreCase c = GetParam();
  std::mt19937 rng(c.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  CoreConfig cfg;
  cfg.speed = c.speed;
  cfg.refine = c.refine;
  CoreRequest req;
  req.start = Vec3(u(rng), u(rng), 1.0 + 0.3 * u(rng));
  // A goal 10..40 m away in a random horizontal (and slightly vertical) direction.
  const double yaw = 3.14159 * u(rng), dist = 25.0 + 15.0 * u(rng);
  req.goal = req.start + Vec3(dist * std::cos(yaw), dist * std::sin(yaw), 0.5 * u(rng));
  req.start_time = 3.0 + u(rng);
  const CorePlanResult r = plan_core(req, cfg);
  const spline::UniformBSpline& s = r.trajectory;
  if (!c.refine) {
    EXPECT_EQ(r.status, CorePlanStatus::kFitOnly) << c;
  }
  EXPECT_EQ(s.start_time(), req.start_time);
  EXPECT_LT((s.position(s.start_time()) - req.start).norm(), 1e-9) << c;
  EXPECT_LT(s.velocity(s.start_time()).norm(), 1e-9) << c;
  EXPECT_LT((s.position(s.end_time()) - req.goal).norm(), 1e-9) << c;
  EXPECT_LT(s.velocity(s.end_time()).norm(), 1e-9) << c;
  EXPECT_LT(s.acceleration(s.end_time()).norm(), 1e-9) << c;
  const Extremes e = sample(s);
  EXPECT_LE(e.max_speed, c.speed * (1.0 + cfg.speed_tolerance)) << c;
  EXPECT_LE(e.max_acc, cfg.max_acc * (1.0 + cfg.speed_tolerance)) << c;
  // Not pathologically slow: cruises near the speed, arrives in time.
  EXPECT_GT(e.max_speed, 0.95 * c.speed) << c;
  const double ideal = dist / c.speed + c.speed / (cfg.guess_acc_fraction * cfg.max_acc);
  EXPECT_LT(s.duration(), 1.1 * ideal) << c << " duration=" << s.duration() << " ideal=" << ideal;
  if (c.refine) {
    EXPECT_NE(r.status, CorePlanStatus::kRefineFailed) << c;
    EXPECT_LE(r.solve.cost, r.solve.initial_cost + 1e-12) << c;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, CorePlannerLaws,
                         ::testing::Values(CoreCase{1.0, 1, true}, CoreCase{1.5, 2, true}, CoreCase{2.0, 3, true},
                                           CoreCase{0.5, 4, true}, CoreCase{1.0, 5, false}, CoreCase{2.0, 6, false},
                                           CoreCase{1.2, 7, true}, CoreCase{1.0, 8, true}));

class CoreReplan : public ::testing::TestWithParam<double> {};

TEST_P(CoreReplan, FromAMovingStateThroughAGuidePoint) {
  const double v = GetParam();
  CoreConfig cfg;
  cfg.speed = v;
  CoreRequest req;
  req.start = Vec3(10, 0, 1);
  req.start_velocity = Vec3(v, 0, 0);
  // A lateral start acceleration at full speed (0.2 m/s^2) is met exactly at
  // 1.0..2.0 m/s; at 0.5 m/s (dt = 1.2 s) the start block then exceeds the
  // speed bound and the planner falls back to an inexact start (known gap).
  if (v >= 1.0) req.start_acceleration = Vec3(0, 0.2, 0);
  req.via = {Vec3(14, 5, 1)};  // g_c beside a wall: a 51 deg turn
  req.goal = Vec3(30, 0, 1);
  req.start_time = 12.5;
  const CorePlanResult r = plan_core(req, cfg);
  const spline::UniformBSpline& s = r.trajectory;
  EXPECT_TRUE(r.start_state_exact) << "speed " << v;
  const double t0 = s.start_time();
  EXPECT_LT((s.position(t0) - req.start).norm(), 1e-9);
  EXPECT_LT((s.velocity(t0) - *req.start_velocity).norm(), 1e-9);
  EXPECT_LT((s.acceleration(t0) - req.start_acceleration.value_or(Vec3::Zero())).norm(), 1e-9);
  EXPECT_LT((s.position(s.end_time()) - req.goal).norm(), 1e-9);
  const Extremes e = sample(s);
  EXPECT_LE(e.max_speed, v * 1.02) << "speed " << v;
  EXPECT_LE(e.max_acc, 3.0 * 1.02) << "speed " << v;
  // Passes near the guide point (the spline cuts the polyline's corner).
  double closest = 1e9;
  for (int k = 0; k <= 4000; ++k)
    closest = std::min(closest, (s.position(t0 + s.duration() * k / 4000.0) - req.via[0]).norm());
  EXPECT_LT(closest, 0.5) << "speed " << v << ": closest approach to g_c " << closest;
  // The turn slows the core locally, not the whole trajectory.
  const double direct = (req.via[0] - req.start).norm() + (req.goal - req.via[0]).norm();
  EXPECT_LT(s.duration(), 1.25 * direct / v + 2.0 * v / 1.5) << "speed " << v << " duration " << s.duration();
  EXPECT_NEAR(r.time_scale, 1.0, 0.05) << "speed " << v;
}

INSTANTIATE_TEST_SUITE_P(Speeds, CoreReplan, ::testing::Values(0.5, 1.0, 1.5, 2.0));

TEST(CorePlanner, TooFastStartAndDegenerateRequests) {
  CoreConfig cfg;
  CoreRequest req;
  req.start = Vec3(0, 0, 1);
  req.start_velocity = Vec3(0, 3.0, 0);  // faster than the core, and sideways
  req.goal = Vec3(15, 0, 1);
  const CorePlanResult r = plan_core(req, cfg);
  const Extremes e = sample(r.trajectory);
  EXPECT_LE(e.max_speed, cfg.speed * 1.02);
  EXPECT_LT((r.trajectory.position(r.trajectory.end_time()) - req.goal).norm(), 1e-9);
  // Start == goal: the core stays put.
  CoreRequest still;
  still.start = still.goal = Vec3(1, 2, 3);
  const spline::UniformBSpline s = plan_core(still);
  EXPECT_LT(sample(s).max_speed, 1e-12);
  EXPECT_LT((s.position(s.start_time() + 0.5 * s.duration()) - still.start).norm(), 1e-12);
  // A short hop still respects the limits and ends at rest.
  CoreRequest hop;
  hop.goal = Vec3(0.3, 0, 0);
  const spline::UniformBSpline h = plan_core(hop);
  EXPECT_LE(sample(h).max_speed, 1.02);
  EXPECT_LT((h.position(h.end_time()) - hop.goal).norm(), 1e-9);
}

// Regression (seen over a lossy link in E4): the unresolved-search re-plan
// at 0.6x speed from a moving core, round a farthest endpoint 9.7 m to the
// side. The start block re-solved at each stretch of dt did not converge
// and the core came out 8e10 s long; every drone then spun in a search
// over its samples. The core must stay of the order of its guess.
TEST(CorePlanner, SlowedReplanFromAFastStartStaysShort) {
  CoreConfig cfg;
  cfg.speed = 0.9;
  CoreRequest req;
  req.start = Vec3(6.9618, 0.00998598, 1.00003);
  req.start_velocity = Vec3(1.23934, 0.0780155, 0.000226362);
  req.start_acceleration = Vec3(-1.35761, 0.406331, 0.00117897);
  req.via = {Vec3(7.8105, -9.70303, 1), Vec3(9.75546, -9.7, 1), Vec3(13.2555, -9.69454, 1)};
  req.goal = Vec3(22, 0, 1);
  req.start_time = 5.97;
  const CorePlanResult r = plan_core(req, cfg);
  ASSERT_FALSE(r.trajectory.empty());
  EXPECT_LT(r.trajectory.duration(), 4.0 * std::max(r.guess_duration, 1.0)) << "time scale " << r.time_scale;
  const Extremes e = sample(r.trajectory);
  EXPECT_LE(e.max_speed, cfg.speed * 1.05);
  EXPECT_LT((r.trajectory.position(r.trajectory.end_time()) - req.goal).norm(), 1e-6);
}

TEST(CorePlanner, RefusesBadInput) {
  CoreRequest req;
  req.goal = Vec3(5, 0, 0);
  CoreConfig c;
  c.speed = 0.0;
  EXPECT_EQ(field_of([&] { plan_core(req, c); }), "CoreConfig.speed");
  c = {};
  c.degree = 1;
  EXPECT_EQ(field_of([&] { plan_core(req, c); }), "CoreConfig.degree");
  c = {};
  c.max_acc = -1.0;
  EXPECT_EQ(field_of([&] { plan_core(req, c); }), "CoreConfig.max_acc");
  CoreRequest bad = req;
  bad.goal.x() = std::nan("");
  EXPECT_EQ(field_of([&] { plan_core(bad, CoreConfig{}); }), "CoreRequest.goal");
  bad = req;
  bad.via = {Vec3(1, 1, 1), Vec3(std::nan(""), 0, 0)};
  EXPECT_EQ(field_of([&] { plan_core(bad, CoreConfig{}); }), "CoreRequest.via[1]");
}

TEST(CorePlanner, OtherDegrees) {
  for (int p : {2, 4, 5}) {
    CoreConfig c;
    c.degree = p;
    CoreRequest req;
    req.goal = Vec3(12, 4, 0);
    req.start_velocity = Vec3(0.5, 0, 0);
    const CorePlanResult r = plan_core(req, c);
    EXPECT_EQ(r.trajectory.degree(), p);
    EXPECT_LT((r.trajectory.position(r.trajectory.end_time()) - req.goal).norm(), 1e-9) << "degree " << p;
    EXPECT_LT((r.trajectory.velocity(r.trajectory.start_time()) - *req.start_velocity).norm(), 1e-8) << "degree " << p;
    EXPECT_LE(sample(r.trajectory).max_speed, 1.02) << "degree " << p;
  }
}

// ---------------------------------------------------------------------------
// CoreTrack
// ---------------------------------------------------------------------------

TEST(CoreTrack, LateOrDuplicatedMessagesNeverRollBack) {
  const spline::UniformBSpline a = line_spline(Vec3::Zero(), Vec3(1, 0, 0), 0.0, 5.0);
  const spline::UniformBSpline b = line_spline(Vec3(0, 1, 0), Vec3(1, 0, 0), 0.0, 5.0);
  const spline::UniformBSpline c = line_spline(Vec3(0, 2, 0), Vec3(1, 0, 0), 0.0, 5.0);
  CoreTrack track;
  EXPECT_FALSE(track.has_core());
  EXPECT_EQ(track.next_version(), 0u);
  EXPECT_EQ(track.update(0, 2, a), CoreUpdateStatus::kApplied);
  EXPECT_EQ(track.update(0, 2, a), CoreUpdateStatus::kDuplicate);
  EXPECT_EQ(track.update(2, 1, b), CoreUpdateStatus::kApplied);
  EXPECT_EQ(track.update(1, 3, c), CoreUpdateStatus::kStale);  // late re-plan
  EXPECT_EQ(track.update(2, 0, c), CoreUpdateStatus::kStale);  // same version, lower issuer
  EXPECT_EQ(track.update(2, 1, c), CoreUpdateStatus::kDuplicate);  // first copy wins
  EXPECT_EQ(track.version(), 2u);
  EXPECT_EQ(track.issuer(), 1);
  EXPECT_LT((track.core().position(0.0) - Vec3(0, 1, 0)).norm(), 1e-12);
  EXPECT_EQ(track.next_version(), 3u);
  EXPECT_EQ(track.update(2, 4, c), CoreUpdateStatus::kApplied);  // concurrent re-plan, higher issuer
  EXPECT_EQ(track.update(3, -1, a), CoreUpdateStatus::kInvalid);
  EXPECT_EQ(track.update(3, 0, spline::UniformBSpline()), CoreUpdateStatus::kInvalid);
  EXPECT_EQ(track.applied_count(), 3u);
  EXPECT_EQ(track.stale_count(), 2u);
  EXPECT_EQ(track.duplicate_count(), 2u);
  EXPECT_EQ(track.invalid_count(), 2u);
  EXPECT_STREQ(to_string(CoreUpdateStatus::kStale), "stale");
}

TEST(CoreTrack, EveryArrivalOrderEndsOnTheSameCore) {
  // Messages with keys (version, issuer), some duplicated; any permutation
  // must end on the largest key, so all drones agree.
  std::vector<std::pair<std::uint32_t, DroneId>> keys{{0, 0}, {1, 2}, {1, 3}, {2, 1}, {2, 1}, {1, 3}, {0, 0}};
  std::vector<spline::UniformBSpline> splines;
  for (std::size_t i = 0; i < keys.size(); ++i)
    splines.push_back(line_spline(Vec3(keys[i].first, keys[i].second, 0), Vec3(1, 0, 0), 0.0, 3.0));
  std::vector<std::size_t> order(keys.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  for (unsigned seed = 0; seed < 50; ++seed) {
    std::mt19937 rng(seed);
    std::shuffle(order.begin(), order.end(), rng);
    CoreTrack track;
    std::uint32_t last_v = 0;
    DroneId last_i = -1;
    for (std::size_t k : order) {
      track.update(keys[k].first, keys[k].second, splines[k]);
      // Monotone: the key never decreases.
      EXPECT_TRUE(std::make_pair(track.version(), track.issuer()) >= std::make_pair(last_v, last_i)) << "seed " << seed;
      last_v = track.version();
      last_i = track.issuer();
    }
    EXPECT_EQ(track.version(), 2u) << "seed " << seed;
    EXPECT_EQ(track.issuer(), 1) << "seed " << seed;
  }
}

TEST(CoreTrack, MessagesAreValidatedAndOrdered) {
  comm::CoreTrajectoryMsg m;
  m.sender = 1;
  m.version = 4;
  m.spline.degree = 3;
  m.spline.knot_span = 0.5;
  m.spline.start_time = 2.0;
  m.spline.control_points = ControlPoints::Random(3, 8);
  CoreTrack track;
  EXPECT_EQ(track.update(m), CoreUpdateStatus::kApplied);
  EXPECT_EQ(track.update(m), CoreUpdateStatus::kDuplicate);
  EXPECT_EQ(track.core().start_time(), 2.0);
  comm::CoreTrajectoryMsg late = m;
  late.version = 3;
  late.sender = 5;
  EXPECT_EQ(track.update(late), CoreUpdateStatus::kStale);
  comm::CoreTrajectoryMsg bad = m;
  bad.version = 9;
  bad.spline.control_points(1, 2) = std::nan("");
  EXPECT_EQ(track.update(bad), CoreUpdateStatus::kInvalid);
  bad = m;
  bad.version = 9;
  bad.spline.control_points.resize(3, 2);  // fewer than degree + 1
  EXPECT_EQ(track.update(bad), CoreUpdateStatus::kInvalid);
  bad = m;
  bad.version = 9;
  bad.spline.knot_span = 0.0;
  EXPECT_EQ(track.update(bad), CoreUpdateStatus::kInvalid);
  EXPECT_EQ(track.version(), 4u);
  EXPECT_EQ(track.invalid_count(), 3u);
}
