// Dynamic maximum speed allocation (section II-C, eq. 7-10): every branch on
// a constructed case, the laws behind our reading of eq. 10, and a closed
// loop like the paper's E1 (Fig. 9).
#include <gtest/gtest.h>

#include <cmath>

#include "formation_test_util.hpp"
#include "vcore/formation.hpp"

using namespace vcore;
using namespace vcore::formation;
using vcore::formation::test::line_spline;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Core along +x at 1 m/s from the origin, from t = 0 for 60 s.
spline::UniformBSpline straight_core(double speed = 1.0) {
  return line_spline(Vec3::Zero(), Vec3(speed, 0, 0), 0.0, 60.0, 0.2);
}

/// Drone with formation offset (0, 2, 0) at time t, `gap` metres behind its
/// slot along x (negative: ahead), flying +x at `speed` for 6 s from t.
struct Scene {
  spline::UniformBSpline core = straight_core();
  spline::UniformBSpline drone;
  SpeedAllocationInput in;
  Scene(double t, double gap, double speed, double v_nominal = 1.0, double lateral = 0.0) {
    const Vec3 offset(0, 2, 0);
    const Vec3 slot = core.position(t) + offset;
    drone = line_spline(slot - Vec3(gap, lateral, 0), Vec3(speed, 0, 0), t, 6.0, 0.1);
    in.now = t;
    in.trajectory = &drone;
    in.core = &core;
    in.offset = offset;
    in.v_max_nominal = v_nominal;
    in.v_max_current = speed;
  }
};

}  // namespace

TEST(SpeedAllocation, BehindSpeedsUpAndReachesItsSlot) {
  Scene s(5.0, 1.0, 1.0);  // 1 m behind, same pace as the core
  const SpeedAllocationResult r = allocate_speed(s.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSpeedUp);
  EXPECT_NEAR(r.e_dev, 1.0, 1e-9);
  EXPECT_NEAR(r.e_signed, 1.0, 1e-9);
  EXPECT_NEAR(r.theta, 0.0, 1e-6);
  EXPECT_NEAR(r.sigma, 4.0 / 3.0, 1e-9);  // fly 4 m instead of 3 m in T_d
  EXPECT_NEAR(r.v_des, 4.0 / 3.0, 1e-9);
  EXPECT_FALSE(r.clamped);
  EXPECT_NEAR(r.knot_span, 0.1 * 0.75, 1e-12);  // dt' = dt v_max / v_des
  // Law: the re-timed trajectory is at the slot at t + T_d.
  spline::UniformBSpline retimed = s.drone;
  retimed.set_knot_span(r.knot_span);
  EXPECT_NEAR((retimed.position(8.0) - (s.core.position(8.0) + s.in.offset)).norm(), 0.0, 1e-9);
  // The literal eq. 10 only matches the core's pace: sigma = 1 here.
  EXPECT_NEAR(r.sigma_paper, 1.0, 1e-9);
  EXPECT_NEAR(r.t_core, 3.0, 1e-9);
}

TEST(SpeedAllocation, AheadSlowsDown) {
  Scene s(5.0, -1.0, 1.0);  // 1 m ahead
  const SpeedAllocationResult r = allocate_speed(s.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSlowDown);
  EXPECT_NEAR(r.e_dev, 1.0, 1e-9);
  EXPECT_NEAR(r.theta, kPi, 1e-6);
  EXPECT_NEAR(r.v_des, 2.0 / 3.0, 1e-9);
  EXPECT_GT(r.knot_span, 0.1);
  spline::UniformBSpline retimed = s.drone;
  retimed.set_knot_span(r.knot_span);
  EXPECT_NEAR((retimed.position(8.0) - (s.core.position(8.0) + s.in.offset)).norm(), 0.0, 1e-9);
}

TEST(SpeedAllocation, SlowDroneBehindAFasterCoreMustExceedTheCoreSpeed) {
  // E1's 0.5 m/s drone, on its slot now but pacing at half the core speed.
  Scene s(2.0, 0.0, 0.5, 0.5);
  const SpeedAllocationResult r = allocate_speed(s.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSpeedUp);
  EXPECT_NEAR(r.e_dev, 1.5, 1e-9);
  EXPECT_NEAR(r.v_des, 1.0, 1e-9);            // on the slot now: matching the pace is enough
  EXPECT_NEAR(r.sigma, r.sigma_paper, 1e-9);  // and both readings agree
  EXPECT_NEAR(r.sigma_paper, 2.0, 1e-9);      // = v_c,avg / v_i,avg for straight flight
  // Already 1 m behind as well: the gap rule asks for more than the core's pace.
  Scene s2(2.0, 1.0, 0.5, 0.5);
  const SpeedAllocationResult r2 = allocate_speed(s2.in);
  EXPECT_GT(r2.v_des, 1.0);
  EXPECT_NEAR(r2.mu_max, 1.5, 1e-9);  // 1.5 * max(v_nominal 0.5, core 1.0)
}

TEST(SpeedAllocation, WithinToleranceKeepsOrRestores) {
  Scene s(5.0, 0.3, 1.2, 1.0);  // 0.3 m behind now, pacing 1.2: -0.3 m at t + T_d
  SpeedAllocationResult r = allocate_speed(s.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kWithinTolerance);
  EXPECT_NEAR(r.e_dev, 0.3, 1e-9);
  EXPECT_NEAR(r.v_des, 1.2, 1e-12);  // keep the current limit
  EXPECT_NEAR(r.knot_span, 0.1, 1e-12);
  EXPECT_FALSE(r.changed());
  SpeedAllocationConfig literal;
  literal.within_tolerance = WithinTolerance::kRestoreNominal;
  r = allocate_speed(s.in, literal);
  EXPECT_NEAR(r.v_des, 1.0, 1e-12);
  EXPECT_NEAR(r.knot_span, 0.12, 1e-12);
}

TEST(SpeedAllocation, LateralDeviationIsIgnored) {
  // 2 m off to the side of the slot, on pace: eq. 7 projects onto u.
  Scene s(5.0, 0.0, 1.0, 1.0, 2.0);
  const SpeedAllocationResult r = allocate_speed(s.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kWithinTolerance);
  EXPECT_NEAR(r.e_dev, 0.0, 1e-9);
  EXPECT_NEAR(r.theta, 0.5 * kPi, 1e-6);
}

TEST(SpeedAllocation, ClampedByMuMaxAndMuMin) {
  Scene behind(5.0, 5.0, 1.0);
  SpeedAllocationResult r = allocate_speed(behind.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSpeedUp);
  EXPECT_TRUE(r.clamped);
  EXPECT_NEAR(r.v_des, 1.5, 1e-9);  // mu_max = 1.5 * max(1, 1)
  SpeedAllocationConfig capped;
  capped.speed_ceiling = 1.2;
  EXPECT_NEAR(allocate_speed(behind.in, capped).v_des, 1.2, 1e-9);

  Scene ahead(5.0, -5.0, 1.0);
  r = allocate_speed(ahead.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSlowDown);
  EXPECT_TRUE(r.clamped);  // sigma = (3 - 5) / 3 < 0
  EXPECT_LT(r.sigma, 0.0);
  EXPECT_NEAR(r.v_des, 0.3, 1e-9);  // mu_min = 0.3 * max(1, 1)
  EXPECT_NEAR(r.knot_span, 0.1 / 0.3, 1e-9);
}

TEST(SpeedAllocation, PaperRuleIsAvailableLiterally) {
  SpeedAllocationConfig paper;
  paper.sigma_rule = SigmaRule::kPaper;
  Scene s(5.0, 1.0, 1.0);  // behind by 1 m, on pace: the literal rule keeps the speed
  const SpeedAllocationResult r = allocate_speed(s.in, paper);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSpeedUp);
  EXPECT_NEAR(r.sigma, 1.0, 1e-9);
  EXPECT_NEAR(r.v_des, 1.0, 1e-9);
}

// The literal sigma of eq. 10 is the core's average speed over the drone's
// (a straight path): a drone ahead of its slot but slower than the core gets
// sigma > 1 in the slow-down case, which eq. 9 bounds by mu_min only. Fed
// back check after check, the limit grew without bound (379 539 m/s in an
// E4 trial of the paper profile): both cases stay within [mu_min, mu_max].
TEST(SpeedAllocation, ThePaperRuleAheadNeverExceedsMuMax) {
  SpeedAllocationConfig paper;
  paper.sigma_rule = SigmaRule::kPaper;
  Scene ahead(5.0, -5.0, 0.5);  // 5 m ahead, flying half the core's speed
  ahead.in.v_max_current = 4.0;  // a limit already grown by earlier checks
  const SpeedAllocationResult r = allocate_speed(ahead.in, paper);
  EXPECT_EQ(r.status, SpeedAllocationCase::kSlowDown);
  EXPECT_NEAR(r.sigma, 2.0, 1e-6);  // 1.0 m/s core / 0.5 m/s drone
  EXPECT_TRUE(r.clamped);
  EXPECT_NEAR(r.v_des, r.mu_max, 1e-9);
  EXPECT_NEAR(r.mu_max, 1.5, 1e-9);
  // Repeated, the limit stays there.
  double v = 4.0;
  for (int k = 0; k < 20; ++k) {
    ahead.in.v_max_current = v;
    v = allocate_speed(ahead.in, paper).v_des;
  }
  EXPECT_LE(v, 1.5 + 1e-9);
}

TEST(SpeedAllocation, CoreNotMoving) {
  Scene s(5.0, 1.0, 1.0, 0.8);
  const spline::UniformBSpline parked = line_spline(Vec3(3, 0, 0), Vec3::Zero(), 0.0, 60.0, 0.2);
  s.in.core = &parked;
  const SpeedAllocationResult r = allocate_speed(s.in);
  EXPECT_EQ(r.status, SpeedAllocationCase::kCoreStopped);
  EXPECT_NEAR(r.v_des, 0.8, 1e-12);  // back to the original limit
  EXPECT_TRUE(r.direction.isZero());
  // A core that reaches its goal inside the window still has a direction.
  const spline::UniformBSpline ending = line_spline(Vec3::Zero(), Vec3(1, 0, 0), 0.0, 6.0, 0.2);
  s.in.core = &ending;
  const SpeedAllocationResult r2 = allocate_speed(s.in);
  EXPECT_NE(r2.status, SpeedAllocationCase::kCoreStopped);
  EXPECT_NEAR(r2.direction.x(), 1.0, 1e-9);
}

TEST(SpeedAllocation, DegenerateInputsNeverThrow) {
  Scene s(5.0, 1.0, 1.0);
  SpeedAllocationInput in = s.in;
  in.trajectory = nullptr;
  EXPECT_EQ(allocate_speed(in).status, SpeedAllocationCase::kInvalidInput);
  in = s.in;
  in.core = nullptr;
  EXPECT_EQ(allocate_speed(in).status, SpeedAllocationCase::kInvalidInput);
  in = s.in;
  in.v_max_nominal = 0.0;
  EXPECT_EQ(allocate_speed(in).status, SpeedAllocationCase::kInvalidInput);
  in = s.in;
  in.now = std::nan("");
  EXPECT_EQ(allocate_speed(in).status, SpeedAllocationCase::kInvalidInput);
  in = s.in;
  in.offset.x() = std::numeric_limits<double>::infinity();
  const SpeedAllocationResult bad = allocate_speed(in);
  EXPECT_EQ(bad.status, SpeedAllocationCase::kInvalidInput);
  EXPECT_EQ(bad.v_des, bad.v_current);  // nothing changed
  EXPECT_NEAR(bad.knot_span, 0.1, 1e-12);
  SpeedAllocationConfig broken;
  broken.check_horizon = -1.0;
  EXPECT_EQ(allocate_speed(s.in, broken).status, SpeedAllocationCase::kInvalidInput);
  // Hovering drone: no path, sigma undefined.
  const spline::UniformBSpline hover = line_spline(Vec3(0, 2, 0), Vec3::Zero(), 5.0, 6.0, 0.1);
  in = s.in;
  in.trajectory = &hover;
  const SpeedAllocationResult h = allocate_speed(in);
  EXPECT_EQ(h.status, SpeedAllocationCase::kDroneStationary);
  EXPECT_NEAR(h.v_des, 1.0, 1e-12);
  // Drone exactly on its slot: theta defined (0), e_dev 0.
  Scene on(5.0, 0.0, 1.0);
  const SpeedAllocationResult o = allocate_speed(on.in);
  EXPECT_EQ(o.status, SpeedAllocationCase::kWithinTolerance);
  EXPECT_EQ(o.theta, 0.0);
}

TEST(SpeedAllocation, ConfigValidationNamesTheField) {
  auto field_of = [](SpeedAllocationConfig c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  SpeedAllocationConfig c;
  EXPECT_EQ(field_of(c), "none");
  c.tau = -0.1;
  EXPECT_EQ(field_of(c), "SpeedAllocationConfig.tau");
  c = {};
  c.check_horizon = 0.0;
  EXPECT_EQ(field_of(c), "SpeedAllocationConfig.check_horizon");
  c = {};
  c.mu_max_factor = 0.9;
  EXPECT_EQ(field_of(c), "SpeedAllocationConfig.mu_max_factor");
  c = {};
  c.mu_min_factor = 1.5;
  EXPECT_EQ(field_of(c), "SpeedAllocationConfig.mu_min_factor");
  c = {};
  c.speed_ceiling = 0.0;
  EXPECT_EQ(field_of(c), "SpeedAllocationConfig.speed_ceiling");
  EXPECT_STREQ(to_string(SpeedAllocationCase::kSpeedUp), "speed_up");
}

// ---------------------------------------------------------------------------
// Closed loop like E1 (Fig. 9): core at 1 m/s along +x, four drones with
// limits 2.0, 1.5, 0.75, 0.5 m/s fly straight at their current limit; from
// t = 2 s the allocation runs every `period` seconds and each drone is
// re-planned (a straight line at the new limit from where it is).
// ---------------------------------------------------------------------------

namespace {

struct LoopCase {
  double v0;
  double period;
};
std::ostream& operator<<(std::ostream& os, const LoopCase& c) {
  return os << "v0=" << c.v0 << " period=" << c.period;
}

/// Returns the largest |gap to the slot| over t in [20, 30] s.
double late_gap(const LoopCase& c, const SpeedAllocationConfig& cfg) {
  const spline::UniformBSpline core = straight_core();
  const Vec3 offset(0, 2, 0);
  Vec3 pos = offset;  // on the slot at t = 0
  double v = c.v0, t = 0.0, next = 2.0, worst = 0.0;
  const double h = 0.01;
  spline::UniformBSpline traj = line_spline(pos, Vec3(v, 0, 0), t, 6.0, 0.1);
  while (t < 30.0 - 1e-9) {
    if (t >= next - 1e-9) {
      traj = line_spline(pos, Vec3(v, 0, 0), t, 6.0, 0.1);
      SpeedAllocationInput in;
      in.now = t;
      in.trajectory = &traj;
      in.core = &core;
      in.offset = offset;
      in.v_max_nominal = c.v0;
      in.v_max_current = v;
      v = allocate_speed(in, cfg).v_des;
      next += c.period;
    }
    pos.x() += v * h;
    t += h;
    if (t >= 20.0) worst = std::max(worst, std::abs(core.position(t).x() - pos.x()));
  }
  return worst;
}

class AllocationLoop : public ::testing::TestWithParam<LoopCase> {};

}  // namespace

TEST_P(AllocationLoop, GapStaysWithinToleranceWithOurReading) {
  const double gap = late_gap(GetParam(), SpeedAllocationConfig{});
  EXPECT_LT(gap, 0.5) << GetParam() << " gap=" << gap;  // tau = 0.5 m
}

TEST_P(AllocationLoop, LiteralEq10FreezesTheInitialGap) {
  // Documents why the default is not the literal formula: after 2 s at its
  // own speed a drone is |v0 - 1| * 2 m off its slot, and matching the
  // core's pace never removes that.
  SpeedAllocationConfig paper;
  paper.sigma_rule = SigmaRule::kPaper;
  const LoopCase c = GetParam();
  const double gap = late_gap(c, paper);
  EXPECT_GT(gap, 0.9 * std::abs(c.v0 - 1.0) * 2.0) << c << " gap=" << gap;
}

INSTANTIATE_TEST_SUITE_P(E1, AllocationLoop,
                         ::testing::Values(LoopCase{2.0, 1.0}, LoopCase{1.5, 1.0}, LoopCase{0.75, 1.0},
                                           LoopCase{0.5, 1.0}, LoopCase{2.0, 0.5}, LoopCase{0.5, 3.0}));
