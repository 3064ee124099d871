// Metrics of hand-made trials against hand-computed values (docs/scenarios.md,
// "What a trial measures"), aggregation over successful trials, and the
// results.json / series.json layout ("Output files").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <unistd.h>

#include <cstdlib>

#include "vcore/core/error.hpp"
#include "vcore/sim/metrics.hpp"
#include "vcore/sim/results.hpp"

namespace vs = vcore::sim;
using vcore::Vec3;
using vcore::Vec3List;

namespace {

/// Sample p(t) at t0, t0 + dt, ..., t1 (velocity by central differences).
vs::DroneSeries sample(const std::function<Vec3(double)>& p, double t0, double t1, double dt, bool with_vel = true) {
  vs::DroneSeries s;
  const int n = static_cast<int>(std::lround((t1 - t0) / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = t0 + k * dt;
    s.t.push_back(t);
    s.position.push_back(p(t));
    if (with_vel) s.velocity.push_back((p(t + 1e-6) - p(t - 1e-6)) / 2e-6);
  }
  return s;
}

/// Degree-1 core from a to b over [0, duration]: constant velocity (b - a) / duration.
vcore::spline::UniformBSpline line_core(const Vec3& a, const Vec3& b, double duration) {
  vcore::ControlPoints q(3, 2);
  q.col(0) = a;
  q.col(1) = b;
  return vcore::spline::UniformBSpline(q, 1, duration, 0.0);
}

/// Two drones flying +x at 1 m/s next to a line core from (0,0,1) to (10,0,1):
/// drone 0 (offset (0,-1,0)) lags 0.5 m behind its slot until it stops at x = 10,
/// drone 1 (offset (0,1,0)) flies its slot exactly in x but 0.3 m off sideways.
vs::TrialRecord two_drone_line() {
  vs::TrialRecord r;
  r.trial = 3;
  r.seed = 42;
  r.method = "test";
  r.speed = 1.0;
  r.reference_core = line_core(Vec3(0, 0, 1), Vec3(10, 0, 1), 10.0);
  r.formation_offsets = {Vec3(0, -1, 0), Vec3(0, 1, 0)};
  r.goals = {Vec3(10, -1, 1), Vec3(10, 1, 1)};
  r.drones.push_back(sample([](double t) { return Vec3(std::min(t - 0.5, 10.0), -1, 1); }, 0.0, 10.5, 0.01));
  r.drones.push_back(sample([](double t) { return Vec3(std::min(t, 10.0), 1.3, 1); }, 0.0, 10.5, 0.01));
  r.time_limit = 120;
  r.min_obstacle_clearance = 0.7;
  r.min_inter_drone_distance = 2.3;
  r.replan_ms = {1.0, 2.0, 3.0};
  return r;
}

}  // namespace

TEST(Metrics, StraightLineLagAndSideOffset) {
  const vs::TrialRecord r = two_drone_line();
  const vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_TRUE(m.success) << m.failure << " " << m.failure_detail;
  EXPECT_EQ(m.failure, vs::Failure::kNone);
  // 10 Hz samples over [0, 10] inclusive.
  EXPECT_EQ(m.e_dev_samples, 101);
  // Drone 0: |u . (p_des - p)| = 0.5 at every sample; drone 1: sideways only -> 0.
  ASSERT_EQ(m.e_dev_per_drone.size(), 2u);
  EXPECT_NEAR(m.e_dev_per_drone[0], 0.5, 1e-9);
  EXPECT_NEAR(m.e_dev_per_drone[1], 0.0, 1e-9);
  EXPECT_NEAR(m.e_dev, 0.25, 1e-9);
  // Centroid x = t - 0.25: each drone 0.25 m off its centroid slot along x.
  EXPECT_NEAR(m.e_dev_centroid, 0.25, 1e-9);
  EXPECT_NEAR(m.e_dev_centroid_per_drone[0], 0.25, 1e-9);
  EXPECT_NEAR(m.e_dev_centroid_per_drone[1], 0.25, 1e-9);
  // Paths: 10.5 m and 10 m.
  EXPECT_NEAR(m.traj_length, 10.25, 1e-9);
  // Drone 0 enters its 0.5 m ball at x = 9.5 (t = 10.0); drone 1 at |x - 10| = 0.4 (t = 9.6).
  EXPECT_NEAR(m.arrival_time[0], 10.0, 1e-9);
  EXPECT_NEAR(m.arrival_time[1], 9.6, 1e-9);
  EXPECT_NEAR(m.traj_time, 10.0, 1e-9);
  // Copied figures.
  EXPECT_EQ(m.trial, 3);
  EXPECT_EQ(m.seed, 42u);
  EXPECT_DOUBLE_EQ(m.min_obstacle_clearance, 0.7);
  EXPECT_DOUBLE_EQ(m.min_inter_drone_distance, 2.3);
  // Series: 10 Hz over the whole record [0, 10.5].
  ASSERT_EQ(m.series.t.size(), 106u);
  EXPECT_NEAR(m.series.t[50], 5.0, 1e-12);
  EXPECT_NEAR(m.series.e_dev[0][50], 0.5, 1e-9);
  EXPECT_NEAR(m.series.lag[0][50], 0.5, 1e-9);  // behind: positive
  EXPECT_NEAR(m.series.speed[0][50], 1.0, 1e-6);
  EXPECT_NEAR(m.series.speed[1][105], 0.0, 1e-6);  // drone 1 at rest at its goal
  EXPECT_NEAR(m.series.position[1][50].x(), 5.0, 1e-9);
  EXPECT_NEAR(m.series.core_end_time, 10.0, 1e-12);
}

// e_dev_core: against the core the planners flew (here 0.5 m behind the
// reference): drone 0, 0.5 m behind the reference slot, is exactly on its
// agreed slot; drone 1 is 0.5 m ahead of it. Without an actual core (a
// baseline) it is measured against the reference core, until the last
// drone arrives (t = 10.0: 101 samples).
TEST(Metrics, DevCoreIsAgainstTheAgreedCoreUntilTheLastArrival) {
  vs::TrialRecord r = two_drone_line();
  const vs::TrialMetrics base = vs::compute_metrics(r);
  EXPECT_EQ(base.e_dev_core_samples, 101);
  EXPECT_NEAR(base.e_dev_core, base.e_dev, 1e-9);
  r.actual_core = sample([](double t) { return Vec3(std::min(t - 0.5, 9.5), 0, 1); }, 0.0, 10.5, 0.1, false);
  const vs::TrialMetrics m = vs::compute_metrics(r);
  ASSERT_EQ(m.e_dev_core_per_drone.size(), 2u);
  EXPECT_NEAR(m.e_dev_core_per_drone[0], 0.0, 1e-9);
  EXPECT_NEAR(m.e_dev_core_per_drone[1], 0.5, 1e-9);
  EXPECT_NEAR(m.e_dev_core, 0.25, 1e-9);
  EXPECT_NEAR(m.e_dev_per_drone[0], 0.5, 1e-9) << "e_dev stays against the reference core";
  // A drone that arrives after the reference core ended is still sampled.
  r.drones[0] = sample([](double t) { return Vec3(std::min(0.8 * t, 10.0), -1, 1); }, 0.0, 13.0, 0.01);
  const vs::TrialMetrics late = vs::compute_metrics(r);
  EXPECT_EQ(late.e_dev_samples, 101);
  EXPECT_NEAR(late.arrival_time[0], 11.875, 1e-9);  // 0.8 t = 9.5
  EXPECT_EQ(late.e_dev_core_samples, 119);           // 0, 0.1, ..., 11.8
}

TEST(Metrics, SpeedFromFiniteDifferencesWhenNoVelocity) {
  vs::TrialRecord r = two_drone_line();
  for (auto& d : r.drones) d.velocity.clear();
  const vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_NEAR(m.series.speed[0][50], 1.0, 1e-9);
  EXPECT_NEAR(m.e_dev, 0.25, 1e-9);
}

TEST(Metrics, DirectionAtRestKeepsTheDirectionOfMotion) {
  // Cubic core along +y that starts and ends at rest (tripled end control points).
  vcore::ControlPoints q(3, 8);
  const double ys[8] = {0, 0, 0, 3, 6, 9, 9, 9};
  for (int i = 0; i < 8; ++i) q.col(i) = Vec3(0, ys[i], 1);
  vs::TrialRecord r;
  r.reference_core = vcore::spline::UniformBSpline(q, 3, 2.0, 0.0);  // domain [0, 10]
  ASSERT_NEAR(r.reference_core.velocity(0.0).norm(), 0.0, 1e-12);
  ASSERT_NEAR(r.reference_core.velocity(10.0).norm(), 0.0, 1e-12);
  r.formation_offsets = {Vec3(1, 0, 0)};
  r.goals = {Vec3(1, 9, 1)};
  // The drone holds its slot 0.4 m behind (along -y) and 0.7 m sideways (+x).
  const auto core = r.reference_core;
  r.drones.push_back(
      sample([&core](double t) -> Vec3 { return core.position(t) + Vec3(1.7, -0.4, 0); }, 0.0, 10.0, 0.01));
  r.time_limit = 100;
  for (double rate : {10.0, 7.0}) {
    vs::MetricsConfig c;
    c.sample_rate_hz = rate;
    const vs::TrialMetrics m = vs::compute_metrics(r, c);
    SCOPED_TRACE(rate);
    EXPECT_NEAR(m.e_dev, 0.4, 1e-9);  // also at the rest samples t = 0 and t = 10
    EXPECT_NEAR(m.series.e_dev[0].front(), 0.4, 1e-9);
    EXPECT_NEAR(m.series.e_dev[0].back(), 0.4, 1e-9);
    EXPECT_EQ(m.e_dev_samples, static_cast<int>(std::floor(10.0 * rate + 1e-9)) + 1);
  }
}

TEST(Metrics, TrajLengthOfAPolyline) {
  // (0,0,0) -> (3,0,0) -> (3,4,0) -> (0,0,0): 3 + 4 + 5 = 12 m, with interior samples.
  vs::TrialRecord r;
  r.reference_core = line_core(Vec3(0, 0, 0), Vec3(1, 0, 0), 1.0);
  r.formation_offsets = {Vec3::Zero()};
  r.goals = {Vec3::Zero()};
  vs::DroneSeries s;
  const Vec3List pts = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0), Vec3(3, 1, 0), Vec3(3, 4, 0),
                        Vec3(1.5, 2, 0), Vec3(0, 0, 0)};
  for (std::size_t k = 0; k < pts.size(); ++k) {
    s.t.push_back(static_cast<double>(k));
    s.position.push_back(pts[k]);
  }
  r.drones.push_back(s);
  const vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_NEAR(m.traj_length, 12.0, 1e-12);
  // Starts inside its goal ball: arrival at t = 0, success.
  EXPECT_NEAR(m.traj_time, 0.0, 1e-12);
  EXPECT_TRUE(m.success);
}

TEST(Metrics, TrajTimeInterpolatesBetweenCoarseSamples) {
  vs::TrialRecord r;
  r.reference_core = line_core(Vec3(0, 0, 0), Vec3(10, 0, 0), 10.0);
  r.formation_offsets = {Vec3::Zero()};
  r.goals = {Vec3(10, 0, 0)};
  r.drones.push_back(sample([](double t) { return Vec3(t, 0, 0); }, 0.0, 10.0, 1.0));
  r.start_time = 0.0;
  const vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_NEAR(m.traj_time, 9.5, 1e-12);  // x = 9.5 between the samples at 9 and 10
}

TEST(Metrics, TrajTimeIsWhenAllAreInsideAtOnce) {
  // Drone 0 is in its ball during [2, 3] and again from 8 on; drone 1 from 5 on -> 8.
  vs::TrialRecord r;
  r.reference_core = line_core(Vec3(0, 0, 0), Vec3(1, 0, 0), 1.0);
  r.formation_offsets = {Vec3::Zero(), Vec3::Zero()};
  r.goals = {Vec3(0, 0, 0), Vec3(0, 5, 0)};
  vs::DroneSeries a, b;
  // Piecewise linear, sampled every 0.5 s; xa = distance of drone 0 to its goal along x.
  auto xa = [](double t) {
    if (t <= 1.5) return 2.0 - t;                        // enters (0.5 m) at t = 1.5
    if (t <= 3.0) return 0.5;                            // on the boundary until 3
    if (t <= 5.0) return 0.5 + (t - 3.0);                // leaves
    if (t <= 8.0) return 2.5 - (t - 5.0) * (2.0 / 3.0);  // back to 0.5 at t = 8
    return 0.5 - (t - 8.0) * 0.1;
  };
  for (int k = 0; k <= 20; ++k) {
    const double t = 0.5 * k;
    a.t.push_back(t);
    a.position.push_back(Vec3(xa(t), 0, 0));
    b.t.push_back(t);
    b.position.push_back(Vec3(0, 5, 0) + Vec3(std::max(0.0, 3.0 - 0.5 * t), 0, 0));  // enters at 2.5 / 0.5 = 5
  }
  r.drones = {a, b};
  const vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_NEAR(m.arrival_time[0], 1.5, 1e-9);
  EXPECT_NEAR(m.arrival_time[1], 5.0, 1e-9);
  EXPECT_NEAR(m.traj_time, 8.0, 1e-9);
}

TEST(Metrics, TimeoutWhenNeverArrivingOrTooLate) {
  vs::TrialRecord r = two_drone_line();
  r.goals[1] = Vec3(20, 1, 1);  // never reached
  vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_FALSE(m.success);
  EXPECT_EQ(m.failure, vs::Failure::kTimeout);
  EXPECT_TRUE(std::isnan(m.traj_time));
  EXPECT_FALSE(m.failure_detail.empty());

  r = two_drone_line();
  r.time_limit = 9.9;  // all arrive at 10.0
  m = vs::compute_metrics(r);
  EXPECT_FALSE(m.success);
  EXPECT_EQ(m.failure, vs::Failure::kTimeout);
  EXPECT_NEAR(m.traj_time, 10.0, 1e-9);
}

TEST(Metrics, RecordedFailureOverridesSuccess) {
  for (vs::Failure f : {vs::Failure::kObstacleCollision, vs::Failure::kDroneCollision, vs::Failure::kOutOfBounds,
                        vs::Failure::kPlannerError, vs::Failure::kTimeout}) {
    vs::TrialRecord r = two_drone_line();
    r.failure = f;
    r.failure_time = 4.2;
    r.failure_detail = "drone 0";
    const vs::TrialMetrics m = vs::compute_metrics(r);
    SCOPED_TRACE(vs::to_string(f));
    EXPECT_FALSE(m.success);
    EXPECT_EQ(m.failure, f);
    EXPECT_DOUBLE_EQ(m.failure_time, 4.2);
    EXPECT_EQ(m.failure_detail, "drone 0");
  }
}

TEST(Metrics, InconsistentRecordIsRefused) {
  vs::TrialRecord r = two_drone_line();
  r.goals.pop_back();
  EXPECT_THROW(vs::compute_metrics(r), vcore::InvalidArgument);
  r = two_drone_line();
  r.drones[0].position.pop_back();
  EXPECT_THROW(vs::compute_metrics(r), vcore::InvalidArgument);
  r = two_drone_line();
  r.drones[1].t[5] = -1.0;
  EXPECT_THROW(vs::compute_metrics(r), vcore::InvalidArgument);
  r = two_drone_line();
  r.drones.clear();
  EXPECT_THROW(vs::compute_metrics(r), vcore::InvalidArgument);
  vs::MetricsConfig c;
  c.sample_rate_hz = 0;
  EXPECT_THROW(vs::compute_metrics(two_drone_line(), c), vcore::ConfigError);
}

TEST(Metrics, MaxStallIsTheLongestSlowStretchBeforeArrival) {
  vs::TrialRecord r = two_drone_line();
  // Drone 1 hovers 3 s at x = 5 (t in [5, 8]), then flies on; it arrives at
  // t = 13. Drone 0 arrives at rest and sits there: after arrival it counts not.
  r.drones[1] = sample(
      [](double t) { return Vec3(t < 5 ? t : (t < 8 ? 5.0 : std::min(t - 3.0, 10.0)), 1.3, 1); }, 0.0, 20.0, 0.01);
  r.failed_replans = 7;
  vs::TrialMetrics m = vs::compute_metrics(r);
  EXPECT_NEAR(m.max_stall_s, 3.0, 0.03);
  EXPECT_EQ(m.failed_replans, 7);
  // Without velocities the same from finite differences.
  r.drones[1].velocity.clear();
  EXPECT_NEAR(vs::compute_metrics(r).max_stall_s, 3.0, 0.03);
  // A drone that never arrives stalls until the record ends.
  r = two_drone_line();
  r.drones[1] = sample([](double t) { return Vec3(std::min(t, 4.0), 1.3, 1); }, 0.0, 10.5, 0.01);
  EXPECT_NEAR(vs::compute_metrics(r).max_stall_s, 6.5, 0.03);
  // Median and max over all trials, failed ones included.
  std::vector<vs::TrialMetrics> ms;
  for (double stop : {1.0, 2.0, 6.0}) {
    vs::TrialRecord x = two_drone_line();
    x.drones[1] = sample([stop](double t) { return Vec3(t < 2 ? t : (t < 2 + stop ? 2.0 : std::min(t - stop, 10.0)), 1.3, 1); },
                         0.0, 20.0, 0.01);
    x.failed_replans = static_cast<int>(stop);
    ms.push_back(vs::compute_metrics(x));
    ms.back().trial = static_cast<int>(ms.size());
  }
  ms[2].success = false;
  const vs::Summary s = vs::aggregate(ms);
  EXPECT_NEAR(s.max_stall_s.median, 2.0, 0.03);
  EXPECT_NEAR(s.max_stall_s.max, 6.0, 0.03);
  EXPECT_EQ(s.max_stall_s.count, 3);
  EXPECT_DOUBLE_EQ(s.failed_replans.median, 2.0);
  EXPECT_DOUBLE_EQ(s.failed_replans.max, 6.0);
}

TEST(Metrics, FailureNamesRoundTrip) {
  for (vs::Failure f : {vs::Failure::kNone, vs::Failure::kObstacleCollision, vs::Failure::kDroneCollision,
                        vs::Failure::kOutOfBounds, vs::Failure::kTimeout, vs::Failure::kPlannerError})
    EXPECT_EQ(vs::failure_from_string(vs::to_string(f)), f);
  EXPECT_STREQ(vs::to_string(vs::Failure::kObstacleCollision), "obstacle_collision");
  EXPECT_THROW(vs::failure_from_string("crash"), vcore::InvalidArgument);
}

TEST(Stats, MedianAndNearestRankP99) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  std::mt19937 rng(7);
  std::shuffle(v.begin(), v.end(), rng);
  vs::Stats s = vs::stats_of(v);
  EXPECT_EQ(s.count, 100);
  EXPECT_DOUBLE_EQ(s.median, 50.5);
  EXPECT_DOUBLE_EQ(s.p99, 99.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  s = vs::stats_of({3.0});
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.p99, 3.0);
  s = vs::stats_of({});
  EXPECT_EQ(s.count, 0);
  EXPECT_TRUE(std::isnan(s.median));
  EXPECT_TRUE(std::isnan(s.mean));
}

TEST(Stats, MeanBesideTheMedianSkewedByOneLongValue) {
  // The paper's solution times are most likely means: one slow solution
  // moves the mean, not the median.
  const vs::Stats s = vs::stats_of({1.0, 1.0, 1.0, 9.0, std::nan("")});
  EXPECT_EQ(s.count, 4);  // the NaN is ignored
  EXPECT_DOUBLE_EQ(s.median, 1.0);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
}

namespace {

vs::TrialMetrics fake(int trial, bool success, double len, double edev, std::vector<double> replan,
                      vs::Failure f = vs::Failure::kNone) {
  vs::TrialMetrics m;
  m.trial = trial;
  m.seed = 100 + static_cast<std::uint64_t>(trial);
  m.method = "vcore";
  m.speed = 1.5;
  m.success = success;
  m.failure = success ? vs::Failure::kNone : f;
  m.traj_length = len;
  m.traj_time = len / 1.5;
  m.e_dev = edev;
  m.e_dev_centroid = edev / 2;
  m.e_dev_per_drone = {edev, edev};
  m.min_obstacle_clearance = len / 100;
  m.min_inter_drone_distance = 2.0;
  m.replan_ms = std::move(replan);
  m.core_replans = trial;
  return m;
}

std::vector<vs::TrialMetrics> three_trials() {
  return {fake(0, true, 10, 1, {1, 2}), fake(1, false, 1000, 50, {100}, vs::Failure::kObstacleCollision),
          fake(2, true, 20, 3, {3, 4, 5}), fake(3, false, 500, 9, {}, vs::Failure::kTimeout)};
}

}  // namespace

TEST(Aggregate, MeansOverSuccessfulTrialsOnly) {
  const vs::Summary s = vs::aggregate(three_trials());
  EXPECT_EQ(s.trials, 4);
  EXPECT_EQ(s.successful, 2);
  EXPECT_DOUBLE_EQ(s.success_rate, 0.5);
  EXPECT_DOUBLE_EQ(s.traj_length, 15.0);
  EXPECT_DOUBLE_EQ(s.traj_time, 10.0);
  EXPECT_DOUBLE_EQ(s.e_dev, 2.0);
  EXPECT_DOUBLE_EQ(s.e_dev_centroid, 1.0);
  EXPECT_DOUBLE_EQ(s.core_replans, 1.0);
  ASSERT_EQ(s.e_dev_per_drone.size(), 2u);
  EXPECT_DOUBLE_EQ(s.e_dev_per_drone[1], 2.0);
  EXPECT_DOUBLE_EQ(s.min_obstacle_clearance, 0.15);
  EXPECT_DOUBLE_EQ(s.worst_obstacle_clearance, 0.1);  // over all trials
  // Replans of the successful trials only: {1,2,3,4,5}.
  EXPECT_EQ(s.replan_ms.count, 5);
  EXPECT_DOUBLE_EQ(s.replan_ms.median, 3.0);
  EXPECT_DOUBLE_EQ(s.replan_ms.max, 5.0);
  ASSERT_EQ(s.failures.size(), 2u);
  EXPECT_EQ(s.failures[0].first, vs::Failure::kObstacleCollision);
  EXPECT_EQ(s.failures[0].second, 1);
  EXPECT_EQ(s.failures[1].first, vs::Failure::kTimeout);
  EXPECT_EQ(s.method, "vcore");
  EXPECT_DOUBLE_EQ(s.speed, 1.5);
}

TEST(Aggregate, IndependentOfTrialOrder) {
  std::vector<vs::TrialMetrics> t = three_trials();
  const vs::Summary a = vs::aggregate(t);
  std::reverse(t.begin(), t.end());
  const vs::Summary b = vs::aggregate(t);
  EXPECT_EQ(a.traj_length, b.traj_length);
  EXPECT_EQ(a.e_dev, b.e_dev);
  EXPECT_EQ(a.replan_ms.median, b.replan_ms.median);
  std::vector<vs::TrialMetrics> rev = three_trials();
  std::reverse(rev.begin(), rev.end());
  const vs::RunInfo run{"s", "vcore", "v0", 4, 100, 1.5, "vcore", {}};
  EXPECT_EQ(vs::results_json(run, a, three_trials()), vs::results_json(run, b, rev));
}

TEST(Aggregate, NoSuccessGivesNullMeans) {
  const vs::Summary s = vs::aggregate({fake(0, false, 5, 1, {1}, vs::Failure::kDroneCollision)});
  EXPECT_DOUBLE_EQ(s.success_rate, 0.0);
  EXPECT_TRUE(std::isnan(s.traj_length));
  const auto j = nlohmann::json::parse(vs::results_json({"s", "m", "v", 1, 0, 1.0, "vcore", {}}, s, {}));
  EXPECT_TRUE(j["summary"]["traj_length"].is_null());
  EXPECT_TRUE(j["summary"]["replan_ms"]["median"].is_null());
  EXPECT_EQ(j["summary"]["failures"]["drone_collision"], 1);
}

TEST(Results, JsonHasEveryContractField) {
  // Real metrics for trial 0 (success) and a collision for trial 1.
  vs::TrialRecord r0 = two_drone_line();
  r0.trial = 0;
  r0.seed = 1;
  r0.world.bounds_min = Vec3(-5, -15, 0);
  r0.world.bounds_max = Vec3(45, 15, 3);
  r0.world.cylinders.push_back({vcore::Vec2(5, 3), 0.4, 3});
  r0.world.boxes.push_back({Vec3(15, 0, 1.5), Vec3(0.5, 10, 3), 30});
  vs::TrialRecord r1 = two_drone_line();
  r1.trial = 1;
  r1.seed = 2;
  r1.failure = vs::Failure::kObstacleCollision;
  r1.failure_time = 3.0;
  r1.failure_detail = "drone 0 vs cylinder 0";
  r1.events.push_back({3.0, 0, -1, Vec3(2.5, -1, 1), "obstacle_collision"});
  r1.solution_ms = {0.8};
  const std::vector<vs::TrialMetrics> trials = {vs::compute_metrics(r1), vs::compute_metrics(r0)};
  const vs::Summary s = vs::aggregate(trials);
  const vs::RunInfo run{"forest-4-linear", "test", "v0.1-3-gabc", 2, 1, 1.0, "vcore", {}};
  const auto j = nlohmann::json::parse(vs::results_json(run, s, trials));

  for (const char* k : {"scenario", "method", "version", "trials", "seed", "summary", "runs"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["scenario"], "forest-4-linear");
  EXPECT_EQ(j["method"], "test");
  EXPECT_EQ(j["version"], "v0.1-3-gabc");
  EXPECT_EQ(j["trials"], 2);
  EXPECT_EQ(j["seed"], 1);
  const auto& js = j["summary"];
  for (const char* k : {"success_rate", "traj_length", "e_dev", "e_dev_centroid", "e_dev_core", "traj_time", "replan_ms",
                        "solution_ms", "failures", "max_stall_s", "failed_replans"})
    EXPECT_TRUE(js.contains(k)) << k;
  for (const char* k : {"median", "max"}) EXPECT_TRUE(js["max_stall_s"].contains(k)) << k;
  for (const char* k : {"median", "max"}) EXPECT_TRUE(js["failed_replans"].contains(k)) << k;
  for (const char* k : {"median", "p99", "max"}) EXPECT_TRUE(js["replan_ms"].contains(k)) << k;
  for (const char* k : {"median", "mean", "max"}) EXPECT_TRUE(js["solution_ms"].contains(k)) << k;
  for (const char* k : {"median", "mean", "max"}) EXPECT_TRUE(js["solution_wall_ms"].contains(k)) << k;
  EXPECT_DOUBLE_EQ(js["success_rate"].get<double>(), 0.5);
  EXPECT_NEAR(js["traj_length"].get<double>(), 10.25, 1e-9);
  EXPECT_NEAR(js["e_dev"].get<double>(), 0.25, 1e-9);
  EXPECT_NEAR(js["traj_time"].get<double>(), 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(js["replan_ms"]["median"].get<double>(), 2.0);
  EXPECT_TRUE(js["solution_ms"]["median"].is_null());  // the only solution was in the failed trial
  EXPECT_EQ(js["failures"]["obstacle_collision"], 1);
  EXPECT_EQ(js["failures"].size(), 1u);

  ASSERT_EQ(j["runs"].size(), 2u);
  const auto& a = j["runs"][0];  // sorted by trial
  for (const char* k : {"trial", "seed", "success", "failure", "traj_length", "e_dev", "traj_time", "core_replans",
                        "min_obstacle_clearance", "min_inter_drone_distance", "e_dev_centroid", "e_dev_core", "max_stall_s",
                        "failed_replans"})
    EXPECT_TRUE(a.contains(k)) << k;
  EXPECT_EQ(a["trial"], 0);
  EXPECT_EQ(a["seed"], 1);
  EXPECT_EQ(a["success"], true);
  EXPECT_TRUE(a["failure"].is_null());
  EXPECT_NEAR(a["e_dev"].get<double>(), 0.25, 1e-9);
  EXPECT_NEAR(a["e_dev_centroid"].get<double>(), 0.25, 1e-9);
  EXPECT_DOUBLE_EQ(a["min_obstacle_clearance"].get<double>(), 0.7);
  EXPECT_EQ(a["core_replans"], 0);
  const auto& b = j["runs"][1];
  EXPECT_EQ(b["trial"], 1);
  EXPECT_EQ(b["success"], false);
  EXPECT_EQ(b["failure"], "obstacle_collision");
  EXPECT_EQ(b["failure_detail"], "drone 0 vs cylinder 0");

  // series.json
  const auto se = nlohmann::json::parse(vs::series_json(run, trials));
  EXPECT_DOUBLE_EQ(se["sample_rate_hz"].get<double>(), 10.0);
  ASSERT_EQ(se["trial_series"].size(), 2u);
  const auto& t0 = se["trial_series"][0];
  EXPECT_EQ(t0["trial"], 0);
  EXPECT_EQ(t0["world"]["cylinders"][0]["radius"], 0.4);
  EXPECT_EQ(t0["world"]["cylinders"][0]["center"].size(), 2u);
  EXPECT_EQ(t0["world"]["boxes"][0]["yaw_deg"], 30);
  EXPECT_EQ(t0["world"]["bounds"]["max"][1], 15);
  EXPECT_EQ(t0["t"].size(), 106u);
  EXPECT_EQ(t0["reference_core"].size(), 106u);
  EXPECT_TRUE(t0["actual_core"].is_null());
  ASSERT_EQ(t0["drones"].size(), 2u);
  for (const char* k : {"position", "speed", "e_dev", "lag"}) EXPECT_EQ(t0["drones"][0][k].size(), 106u) << k;
  EXPECT_EQ(t0["drones"][0]["e_dev"][50], 0.5);
  EXPECT_EQ(se["trial_series"][1]["events"][0]["kind"], "obstacle_collision");
  vs::ResultsConfig one;
  one.max_series_trials = 1;
  EXPECT_EQ(nlohmann::json::parse(vs::series_json(run, trials, one))["trial_series"].size(), 1u);

  // Files.
  const auto dir = std::filesystem::temp_directory_path() / ("vcore_test_metrics_" + std::to_string(::getpid()));
  vs::write_results(dir.string(), run, s, trials);
  for (const char* f : {"results.json", "series.json", "summary.md"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  std::ifstream in(dir / "results.json");
  EXPECT_EQ(nlohmann::json::parse(in), j);
  std::filesystem::remove_all(dir);
}

TEST(Results, SummaryTableHasThePapersColumns) {
  std::vector<vs::SummaryRow> rows;
  for (double v : {1.0, 1.5, 2.0}) {
    std::vector<vs::TrialMetrics> t = three_trials();
    for (auto& m : t) m.speed = v;
    rows.push_back({"forest", vs::aggregate(t)});
  }
  const std::string table = vs::format_summary_table(rows);
  for (const char* h : {"method", "speed (m/s)", "traj len (m)", "success (%)", "e_dev (m)", "traj time (s)", "n"})
    EXPECT_NE(table.find(h), std::string::npos) << h << "\n" << table;
  EXPECT_EQ(table.find("solution"), std::string::npos) << table;  // no solution samples
  EXPECT_EQ(table.find("scenario"), std::string::npos) << table;  // one scenario
  EXPECT_NE(table.find("15.00"), std::string::npos) << table;
  EXPECT_NE(table.find("50.00"), std::string::npos) << table;
  EXPECT_NE(table.find("2/4"), std::string::npos) << table;
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 5) << table;  // header, rule, 3 rows
  rows[0].summary.solution_ms.count = 1;
  rows[0].summary.solution_ms.median = 0.84;
  rows[1].scenario = "wall";
  const std::string t2 = vs::format_summary_table(rows);
  EXPECT_NE(t2.find("solution (ms)"), std::string::npos) << t2;
  EXPECT_NE(t2.find("0.84"), std::string::npos) << t2;
  EXPECT_NE(t2.find("scenario"), std::string::npos) << t2;
  const std::string md = vs::summary_markdown(rows);
  EXPECT_NE(md.find("| method |"), std::string::npos) << md;
  EXPECT_NE(md.find("obstacle_collision 1"), std::string::npos) << md;
}

TEST(Results, SpeedColumnLikeThePaper) {
  std::vector<vs::SummaryRow> rows;
  for (double v : {1.0, 0.75, 2.0}) {
    vs::Summary s;
    s.method = "vcore";
    s.speed = v;
    rows.push_back({"x", s});
  }
  const std::string t = vs::format_summary_table(rows);
  EXPECT_NE(t.find(" 1.0 "), std::string::npos) << t;
  EXPECT_NE(t.find(" 0.75 "), std::string::npos) << t;
  EXPECT_NE(t.find(" 2.0 "), std::string::npos) << t;
}

#ifdef VCORE_SOURCE_DIR
// The plotting step end to end on written results (skipped without matplotlib).
TEST(Results, PlotScriptWritesTheFigures) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no /usr/bin/python3 with matplotlib";
  vs::TrialRecord r0 = two_drone_line();
  r0.trial = 0;
  r0.world.bounds_min = Vec3(-5, -5, 0);
  r0.world.bounds_max = Vec3(15, 5, 3);
  r0.world.cylinders.push_back({vcore::Vec2(5, 3), 0.4, 3});
  r0.world.boxes.push_back({Vec3(8, -3, 1.5), Vec3(0.5, 2, 3), 30});
  r0.actual_core = r0.drones[1];
  r0.events.push_back({3.0, 0, -1, Vec3(2.5, -1, 1), "obstacle_collision"});
  const std::vector<vs::TrialMetrics> trials = {vs::compute_metrics(r0)};
  const vs::RunInfo run{"plot-test", "test", "v0", 1, 42, 1.0, "vcore", {}};
  const auto dir = std::filesystem::temp_directory_path() / ("vcore_test_plot_" + std::to_string(::getpid()));
  vs::write_results(dir.string(), run, vs::aggregate(trials), trials);
  const std::string cmd = std::string("/usr/bin/python3 '") + VCORE_SOURCE_DIR + "/scripts/plot_results.py' '" +
                          dir.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (const char* f : {"topview.png", "edev.png", "speed.png"}) {
    ASSERT_TRUE(std::filesystem::exists(dir / f)) << f;
    EXPECT_GT(std::filesystem::file_size(dir / f), 1000u) << f;
  }
  std::filesystem::remove_all(dir);
}
#endif
