// Law-based tests of module spline: polynomial reproduction, continuity,
// convex hull, derivative consistency, fit round trip, bad input.
#include <gtest/gtest.h>

#include <random>

#include "vcore/spline.hpp"

using namespace vcore;
using namespace vcore::spline;

namespace {

ControlPoints random_points(int n, std::mt19937& rng, double scale = 3.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Vec3(u(rng), u(rng), u(rng));
  return q;
}

struct DegreeCase {
  int degree;
  unsigned seed;
};
std::ostream& operator<<(std::ostream& os, const DegreeCase& c) {
  return os << "degree=" << c.degree << " seed=" << c.seed;
}

class SplineLaws : public ::testing::TestWithParam<DegreeCase> {};

}  // namespace

TEST_P(SplineLaws, ContinuityAtKnots) {
  const auto [p, seed] = GetParam();
  std::mt19937 rng(seed);
  UniformBSpline s(random_points(p + 6, rng), p, 0.37, 1.25);
  for (int k = 1; k < s.num_segments(); ++k) {
    const double t = s.start_time() + k * s.knot_span();
    for (int r = 0; r < p; ++r) {
      // C^{p-1}: left and right limits agree.
      const Vec3 left = s.derivative(t - 1e-9, r), right = s.derivative(t + 1e-9, r);
      EXPECT_LT((left - right).norm(), 1e-5 * (1.0 + left.norm())) << "knot " << k << " order " << r;
    }
  }
}

TEST_P(SplineLaws, ConvexHull) {
  const auto [p, seed] = GetParam();
  std::vector<double> w(p + 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::mt19937 rng(seed);
  for (int i = 0; i < 50; ++i) {
    UniformBSpline::basis(p, u(rng), 0, 1.0, w.data());
    double sum = 0.0;
    for (double v : w) {
      EXPECT_GE(v, -1e-14);
      sum += v;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  UniformBSpline s(random_points(p + 5, rng), p, 0.5);
  for (double t = s.start_time(); t <= s.end_time(); t += 0.01) {
    const int k = std::min(static_cast<int>((t - s.start_time()) / s.knot_span()), s.num_segments() - 1);
    const ControlPoints local = s.control_points().middleCols(k, p + 1);
    const Vec3 x = s.position(t);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(x(a), local.row(a).minCoeff() - 1e-12);
      EXPECT_LE(x(a), local.row(a).maxCoeff() + 1e-12);
    }
  }
}

TEST_P(SplineLaws, DerivativeMatchesFiniteDifferenceAndDerivativeSpline) {
  const auto [p, seed] = GetParam();
  if (p < 2) GTEST_SKIP() << "degree 1 has no derivative spline";
  std::mt19937 rng(seed);
  UniformBSpline s(random_points(p + 4, rng), p, 0.4, -2.0);
  UniformBSpline d = s.derivative_spline();
  EXPECT_EQ(d.degree(), p - 1);
  EXPECT_DOUBLE_EQ(d.start_time(), s.start_time());
  EXPECT_NEAR(d.end_time(), s.end_time(), 1e-12);
  const double h = 1e-6;
  for (double t = s.start_time() + 0.013; t < s.end_time() - 0.013; t += 0.071) {
    const Vec3 fd = (s.position(t + h) - s.position(t - h)) / (2 * h);
    EXPECT_LT((fd - s.velocity(t)).norm(), 1e-5);
    EXPECT_LT((d.position(t) - s.velocity(t)).norm(), 1e-10);
    EXPECT_LT((d.velocity(t) - s.acceleration(t)).norm(), 1e-9);
  }
}

TEST_P(SplineLaws, FitOfSplineSamplesGivesItBack) {
  const auto [p, seed] = GetParam();
  std::mt19937 rng(seed);
  const int segments = 7;
  UniformBSpline s(random_points(segments + p, rng), p, 0.3, 0.5);
  Vec3List pts;
  for (int k = 0; k <= segments; ++k) pts.push_back(s.position(s.start_time() + k * s.knot_span()));
  FitConfig c;
  c.degree = p;
  c.knot_span = s.knot_span();
  c.start_time = s.start_time();
  c.start_velocity = s.velocity(s.start_time());
  c.end_velocity = s.velocity(s.end_time());
  c.start_acceleration = s.acceleration(s.start_time());
  c.end_acceleration = s.acceleration(s.end_time());
  const UniformBSpline f = fit_waypoints(pts, c);
  ASSERT_EQ(f.num_control_points(), s.num_control_points());
  if (p <= 5) {  // fully determined: the control points themselves come back
    EXPECT_LT((f.control_points() - s.control_points()).cwiseAbs().maxCoeff(), 1e-7);
  }
  for (int k = 0; k <= segments; ++k) {
    const double t = s.start_time() + k * s.knot_span();
    EXPECT_LT((f.position(t) - s.position(t)).norm(), 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, SplineLaws,
                         ::testing::Values(DegreeCase{1, 1}, DegreeCase{2, 2}, DegreeCase{3, 3},
                                           DegreeCase{3, 33}, DegreeCase{4, 4}, DegreeCase{5, 5},
                                           DegreeCase{7, 7}));

TEST(Spline, CubicPolynomialIsReproducedExactly) {
  // x(t) = a + b t + c t^2 + d t^3 per axis lies in the cubic spline space.
  const Eigen::Matrix<double, 3, 4> coef = (Eigen::Matrix<double, 3, 4>() << 1, -2, 0.5, 0.3,  //
                                            0, 1, -1, 0.2,                                   //
                                            2, 0, 0, -0.1)
                                               .finished();
  auto poly = [&](double t, int r) {
    Vec3 v = Vec3::Zero();
    for (int j = r; j < 4; ++j) {
      double f = 1.0;
      for (int i = 0; i < r; ++i) f *= (j - i);
      v += coef.col(j) * f * std::pow(t, j - r);
    }
    return v;
  };
  Vec3List pts;
  const double dt = 0.25;
  for (int k = 0; k <= 12; ++k) pts.push_back(poly(k * dt, 0));
  FitConfig c;
  c.knot_span = dt;
  c.start_velocity = poly(0, 1);
  c.start_acceleration = poly(0, 2);
  c.end_velocity = poly(12 * dt, 1);
  c.end_acceleration = poly(12 * dt, 2);
  const UniformBSpline s = fit_waypoints(pts, c);
  for (double t = 0.0; t <= 3.0; t += 0.0137) {
    EXPECT_LT((s.position(t) - poly(t, 0)).norm(), 1e-9) << "t=" << t;
    EXPECT_LT((s.velocity(t) - poly(t, 1)).norm(), 1e-8) << "t=" << t;
    EXPECT_LT((s.jerk(t) - poly(t, 3)).norm(), 1e-6) << "t=" << t;
  }
}

TEST(Spline, QuadraticIsReproducedBySplinesOfHigherDegree) {
  for (int p = 2; p <= 5; ++p) {
    Vec3List pts;
    auto f = [](double t) { return Vec3(t * t, 1 - t, 0.5 * t * t - t); };
    for (int k = 0; k <= 10; ++k) pts.push_back(f(0.2 * k));
    FitConfig c;
    c.degree = p;
    c.knot_span = 0.2;
    c.start_velocity = Vec3(0, -1, -1);
    c.end_velocity = Vec3(4, -1, 1);
    c.start_acceleration = Vec3(2, 0, 1);
    c.end_acceleration = Vec3(2, 0, 1);
    const UniformBSpline s = fit_waypoints(pts, c);
    for (double t = 0; t <= 2.0; t += 0.05) EXPECT_LT((s.position(t) - f(t)).norm(), 1e-8) << "p=" << p;
  }
}

TEST(Spline, KnotSpanRescaleScalesSpeedKeepsPath) {
  std::mt19937 rng(11);
  UniformBSpline s(random_points(9, rng), 3, 0.2);
  UniformBSpline r = s;
  r.set_knot_span(0.4);  // v_des = v_max / 2
  EXPECT_NEAR(r.duration(), 2 * s.duration(), 1e-12);
  for (double u = 0; u <= 1; u += 0.1) {
    const double ts = s.start_time() + u * s.duration(), tr = r.start_time() + u * r.duration();
    EXPECT_LT((s.position(ts) - r.position(tr)).norm(), 1e-12);
    EXPECT_LT((s.velocity(ts) - 2 * r.velocity(tr)).norm(), 1e-9);
  }
  EXPECT_NEAR(s.arc_length(), r.arc_length(), 1e-9);
}

TEST(Spline, ArcLengthOfStraightLine) {
  ControlPoints q(3, 8);
  for (int i = 0; i < 8; ++i) q.col(i) = Vec3(i, 2 * i, 0);  // equally spaced: constant speed
  UniformBSpline s(q, 3, 0.5);
  // A uniform cubic with collinear, equally spaced points runs from Q1 to Q6.
  EXPECT_NEAR(s.arc_length(), (q.col(6) - q.col(1)).norm(), 1e-9);
  EXPECT_NEAR(s.velocity(1.0).norm(), std::sqrt(5.0) / 0.5, 1e-9);
}

TEST(Spline, ControlPointTimeIsWhereThePointDominates) {
  std::mt19937 rng(5);
  UniformBSpline s(random_points(10, rng), 3, 0.3, 2.0);
  EXPECT_DOUBLE_EQ(s.control_point_time(1), 2.0);
  EXPECT_DOUBLE_EQ(s.control_point_time(4), 2.9);
}

TEST(Spline, RefusesBadInput) {
  ControlPoints q = ControlPoints::Zero(3, 6);
  EXPECT_THROW(UniformBSpline(q, 0, 0.1), ConfigError);
  EXPECT_THROW(UniformBSpline(q, 16, 0.1), ConfigError);
  EXPECT_THROW(UniformBSpline(q, 3, 0.0), ConfigError);
  EXPECT_THROW(UniformBSpline(q, 3, -1.0), ConfigError);
  EXPECT_THROW(UniformBSpline(q, 3, std::nan("")), ConfigError);
  EXPECT_THROW(UniformBSpline(q, 6, 0.1), ConfigError);  // too few points
  ControlPoints bad = q;
  bad(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(UniformBSpline(bad, 3, 0.1), ConfigError);
  try {
    UniformBSpline(q, 3, -0.5);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "UniformBSpline.knot_span");
    EXPECT_NE(std::string(e.what()).find("-0.5"), std::string::npos);
  }
  Vec3List pts = {Vec3::Zero(), Vec3::Ones()};
  FitConfig c;
  c.knot_span = 0;
  EXPECT_THROW(fit_waypoints(pts, c), ConfigError);
  c.knot_span = 0.1;
  EXPECT_THROW(fit_waypoints({Vec3::Zero()}, c), ConfigError);
  pts[1](0) = std::nan("");
  EXPECT_THROW(fit_waypoints(pts, c), ConfigError);
  UniformBSpline good(q, 3, 0.1);
  EXPECT_THROW(good.set_knot_span(0.0), ConfigError);
}

TEST(Spline, CholmodBackendAgreesWithEigen) {
  if (!cholmod_available()) GTEST_SKIP() << "built without CHOLMOD";
  Vec3List pts;
  for (int k = 0; k <= 40; ++k) pts.push_back(Vec3(std::sin(0.3 * k), std::cos(0.2 * k), 0.1 * k));
  FitConfig c;
  c.knot_span = 0.1;
  c.start_velocity = Vec3::Zero();
  c.end_velocity = Vec3::Zero();
  const UniformBSpline a = fit_waypoints(pts, c);
  c.solver = FitSolver::kCholmod;
  const UniformBSpline b = fit_waypoints(pts, c);
  EXPECT_LT((a.control_points() - b.control_points()).cwiseAbs().maxCoeff(), 1e-9);
}
