// Law-based tests of the formation cost terms: the core penalty J_v (eq. 4-5)
// and the EGO-formation normalised-Laplacian cost (baseline). Gradients vs
// finite differences at seeded random points; invariances of the Laplacian.
#include <gtest/gtest.h>

#include <random>

#include "formation_test_util.hpp"
#include "vcore/formation.hpp"

using namespace vcore;
using namespace vcore::formation;
using vcore::formation::test::gradient_error;
using vcore::formation::test::line_spline;
using vcore::formation::test::random_points;

namespace {

struct GradCase {
  int degree;
  unsigned seed;
  bool scaled;
};
std::ostream& operator<<(std::ostream& os, const GradCase& c) {
  return os << "degree=" << c.degree << " seed=" << c.seed << " scale_by_knot_span=" << c.scaled;
}

class CorePenaltyGradient : public ::testing::TestWithParam<GradCase> {};

}  // namespace

TEST_P(CorePenaltyGradient, MatchesFiniteDifferences) {
  const GradCase c = GetParam();
  std::mt19937 rng(c.seed);
  const spline::UniformBSpline core(random_points(c.degree + 8, rng, 4.0), c.degree, 0.4, 0.3);
  const ControlPoints q = random_points(c.degree + 12, rng, 5.0);
  CorePenalty term(CorePenaltyConfig{2.0, c.scaled}, &core);
  const opt::SplineView s{q, c.degree, 0.27, 0.1, c.degree};
  ControlPoints g = ControlPoints::Zero(3, q.cols());
  const double cost = term.evaluate(s, g);
  ASSERT_GT(cost, 0.0) << c << ": the random case must have points outside R";
  EXPECT_LT(gradient_error(term, s), 1e-5) << c;
  // Fixed points get no gradient.
  EXPECT_EQ(g.leftCols(c.degree).norm(), 0.0) << c;
}

INSTANTIATE_TEST_SUITE_P(Seeds, CorePenaltyGradient,
                         ::testing::Values(GradCase{3, 1, false}, GradCase{3, 2, true}, GradCase{3, 3, false},
                                           GradCase{4, 4, false}, GradCase{5, 5, true}, GradCase{2, 6, false}));

TEST(CorePenalty, ZeroInsideRadiusAndValueOutside) {
  // Core at rest at the origin; control points at known distances.
  const spline::UniformBSpline core = line_spline(Vec3::Zero(), Vec3::Zero(), 0.0, 5.0);
  ControlPoints q(3, 6);
  q << 0.5, 1.0, 2.0, 3.0, 0.0, 0.0,  //
      0.0, 0.0, 0.0, 0.0, 4.0, 0.0,   //
      0.0, 0.0, 0.0, 0.0, 0.0, -1.5;
  CorePenalty term(CorePenaltyConfig{1.5, false}, &core);
  ControlPoints g = ControlPoints::Zero(3, 6);
  const double cost = term.evaluate(opt::SplineView{q, 3, 0.5, 0.0, 0}, g);
  // (2 - 1.5)^2 + (3 - 1.5)^2 + (4 - 1.5)^2; 0.5, 1.0 and exactly R give 0.
  EXPECT_NEAR(cost, 0.25 + 2.25 + 6.25, 1e-12);
  EXPECT_EQ(g.col(0).norm() + g.col(1).norm() + g.col(5).norm(), 0.0);
  // Gradient points away from the core (descent pulls toward it).
  EXPECT_GT(g(0, 3), 0.0);
  EXPECT_GT(g(1, 4), 0.0);
  // Integral form: times dt.
  CorePenalty scaled(CorePenaltyConfig{1.5, true}, &core);
  ControlPoints g2 = ControlPoints::Zero(3, 6);
  EXPECT_NEAR(scaled.evaluate(opt::SplineView{q, 3, 0.5, 0.0, 0}, g2), 0.5 * cost, 1e-12);
}

TEST(CorePenalty, ComparesAtTheSameGlobalTime) {
  // Core moving along +x at 1 m/s; the drone's control points exactly on the
  // core at their control-point times -> zero cost; shifted in time -> cost.
  const spline::UniformBSpline core = line_spline(Vec3::Zero(), Vec3(1, 0, 0), 10.0, 20.0);
  const spline::UniformBSpline on_core = line_spline(Vec3(2, 0, 0), Vec3(1, 0, 0), 12.0, 5.0, 0.3);
  CorePenalty term(CorePenaltyConfig{0.5, false}, &core);
  ControlPoints g = ControlPoints::Zero(3, on_core.num_control_points());
  const opt::SplineView s{on_core.control_points(), 3, 0.3, 12.0, 0};
  EXPECT_NEAR(term.evaluate(s, g), 0.0, 1e-12);
  const opt::SplineView late{on_core.control_points(), 3, 0.3, 14.0, 0};  // 2 s late: 2 m behind
  EXPECT_NEAR(term.evaluate(late, g), on_core.num_control_points() * 1.5 * 1.5, 1e-9);
}

TEST(CorePenalty, NoCoreNoCostAndCheapSwitch) {
  CorePenalty term(CorePenaltyConfig{1.0, false});
  ControlPoints q = ControlPoints::Constant(3, 5, 10.0), g = ControlPoints::Zero(3, 5);
  EXPECT_EQ(term.evaluate(opt::SplineView{q, 3, 0.5, 0.0, 0}, g), 0.0);
  const spline::UniformBSpline a = line_spline(Vec3::Zero(), Vec3::Zero(), 0.0, 3.0);
  const spline::UniformBSpline b = line_spline(Vec3::Constant(10.0), Vec3::Zero(), 0.0, 3.0);
  term.set_core(&a);
  EXPECT_GT(term.evaluate(opt::SplineView{q, 3, 0.5, 0.0, 0}, g), 0.0);
  term.set_core(&b);
  EXPECT_EQ(term.evaluate(opt::SplineView{q, 3, 0.5, 0.0, 0}, g), 0.0);
  term.set_radius(2.0);
  EXPECT_EQ(term.radius(), 2.0);
}

// The core positions are kept between evaluations (one solve asks the
// same times again and again): every evaluation still equals a fresh
// term's, when the control-point times change, the first free point
// moves, or the core is changed in place (same object, same size).
TEST(CorePenalty, KeptCorePositionsFollowEveryChange) {
  spline::UniformBSpline core = line_spline(Vec3::Zero(), Vec3(1, 0, 0), 0.0, 20.0);
  const spline::UniformBSpline drone = line_spline(Vec3(0, 2, 0), Vec3(1.2, 0, 0), 0.0, 5.0, 0.3);
  const ControlPoints& q = drone.control_points();
  const int n = static_cast<int>(q.cols());
  CorePenalty kept(CorePenaltyConfig{0.5, false}, &core);
  auto check = [&](const opt::SplineView& s, const char* what) {
    ControlPoints g1 = ControlPoints::Zero(3, n), g2 = ControlPoints::Zero(3, n);
    const double a = kept.evaluate(s, g1);
    const double b = CorePenalty(CorePenaltyConfig{0.5, false}, &core).evaluate(s, g2);
    EXPECT_EQ(a, b) << what;
    EXPECT_EQ((g1 - g2).cwiseAbs().maxCoeff(), 0.0) << what;
    return a;
  };
  const double first = check(opt::SplineView{q, 3, 0.3, 0.0, 0}, "first");
  EXPECT_EQ(check(opt::SplineView{q, 3, 0.3, 0.0, 0}, "again"), first);
  EXPECT_NE(check(opt::SplineView{q, 3, 0.3, 1.0, 0}, "later start"), first);
  EXPECT_NE(check(opt::SplineView{q, 3, 0.4, 0.0, 0}, "other knot span"), first);
  check(opt::SplineView{q, 3, 0.3, 0.0, 3}, "first free 3");
  check(opt::SplineView{q, 3, 0.3, 0.0, 0}, "first free 0 again");
  // The same core object, moved 1 m in y in place: the kept positions are stale.
  ControlPoints cq = core.control_points();
  cq.row(1).array() += 1.0;
  core = spline::UniformBSpline(cq, core.degree(), core.knot_span(), core.start_time());
  EXPECT_NE(check(opt::SplineView{q, 3, 0.3, 0.0, 0}, "core moved in place"), first);
}

TEST(CorePenalty, RefusesBadRadius) {
  for (double r : {0.0, -1.0, std::nan("")}) {
    try {
      CorePenalty t(CorePenaltyConfig{r, false});
      ADD_FAILURE() << "radius " << r << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), "CorePenaltyConfig.radius");
    }
  }
}

// ---------------------------------------------------------------------------
// Normalised-Laplacian formation cost
// ---------------------------------------------------------------------------

namespace {

struct LapCase {
  int n;
  unsigned seed;
};
std::ostream& operator<<(std::ostream& os, const LapCase& c) { return os << "n=" << c.n << " seed=" << c.seed; }

class LaplacianLaws : public ::testing::TestWithParam<LapCase> {};

Vec3List random_list(int n, std::mt19937& rng, double scale) {
  const ControlPoints q = random_points(n, rng, scale);
  Vec3List out;
  for (int i = 0; i < n; ++i) out.push_back(q.col(i));
  return out;
}

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond qr(g(rng), g(rng), g(rng), g(rng));
  qr.normalize();
  return qr.toRotationMatrix();
}

}  // namespace

TEST_P(LaplacianLaws, PointGradientMatchesFiniteDifferences) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  const Vec3List des = random_list(n, rng, 3.0);
  Vec3List p = random_list(n, rng, 3.0);
  for (int self = 0; self < n; ++self) {
    Vec3 g;
    laplacian_formation_distance(p, des, self, &g);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a) {
      Vec3List pp = p, pm = p;
      pp[self](a) += h;
      pm[self](a) -= h;
      const double fd = (laplacian_formation_distance(pp, des, self) - laplacian_formation_distance(pm, des, self)) / (2 * h);
      EXPECT_NEAR(fd, g(a), 1e-6 * std::max(1.0, std::abs(g(a)))) << GetParam() << " self=" << self << " axis=" << a;
    }
  }
}

TEST_P(LaplacianLaws, InvariantToSimilarityTransforms) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  const Vec3List des = random_list(n, rng, 3.0);
  const Vec3List p = random_list(n, rng, 3.0);
  const Mat3 Rot = random_rotation(rng);
  std::uniform_real_distribution<double> us(0.3, 4.0);
  const double scale = us(rng);
  const Vec3 shift = random_points(1, rng, 10.0).col(0);
  Vec3List pt = p, dt = des;
  for (int i = 0; i < n; ++i) {
    pt[i] = scale * Rot * p[i] + shift;
    dt[i] = 2.0 * Rot.transpose() * des[i] - shift;  // transform the desired formation too
  }
  Vec3 g, gt;
  const double f = laplacian_formation_distance(p, des, 0, &g);
  ASSERT_GT(f, 1e-6) << GetParam();
  EXPECT_NEAR(laplacian_formation_distance(pt, des, 0, &gt), f, 1e-10 * (1 + f)) << GetParam();
  // Gradient is equivariant: g(transformed) = Rot g / scale.
  EXPECT_LT((gt - Rot * g / scale).norm(), 1e-8 * (1 + g.norm())) << GetParam();
  EXPECT_NEAR(laplacian_formation_distance(p, dt, 0), f, 1e-10 * (1 + f)) << GetParam();
  // A similarity image of the desired formation has zero distance.
  EXPECT_NEAR(laplacian_formation_distance(dt, des, 0), 0.0, 1e-20) << GetParam();
}

TEST_P(LaplacianLaws, CostTermGradientOverTrajectories) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  const Vec3List des = random_list(n, rng, 3.0);
  std::vector<spline::UniformBSpline> others;
  for (int j = 0; j < n; ++j) others.emplace_back(random_points(10, rng, 4.0), 3, 0.5, 0.0);
  const int self = static_cast<int>(seed % n);
  LaplacianFormationCost term(des, self);
  for (int j = 0; j < n; ++j) term.set_trajectory(j, &others[j]);
  const ControlPoints q = random_points(12, rng, 4.0);
  const opt::SplineView s{q, 3, 0.37, 0.2, 3};
  ControlPoints g = ControlPoints::Zero(3, q.cols());
  ASSERT_GT(term.evaluate(s, g), 0.0) << GetParam();
  EXPECT_LT(gradient_error(term, s), 1e-5) << GetParam();
  EXPECT_EQ(g.leftCols(3).norm(), 0.0) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Seeds, LaplacianLaws,
                         ::testing::Values(LapCase{3, 11}, LapCase{3, 12}, LapCase{4, 13}, LapCase{5, 14},
                                           LapCase{7, 15}, LapCase{12, 16}));

TEST(LaplacianFormationCost, ZeroWhenTheSwarmFliesTheFormationScaledAndRotated) {
  // Desired: a 3-D tetrahedron. Actual: rotated, scaled by 1.7, flying along +x.
  const Vec3List des{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 2}};
  const Mat3 Rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  // The others' trajectories cover a longer window than self's so that every
  // control-point time of self lies inside their domains.
  std::vector<spline::UniformBSpline> traj;
  const Vec3 vel(1.2, 0, 0);
  for (const Vec3& d : des) traj.push_back(line_spline(1.7 * Rot * d - vel, vel, -1.0, 8.0, 0.3));
  LaplacianFormationCost term(des, 2);
  for (int j = 0; j < 4; ++j) term.set_trajectory(j, &traj[j]);
  const spline::UniformBSpline me = line_spline(1.7 * Rot * des[2], vel, 0.0, 6.0, 0.3);
  ControlPoints g = ControlPoints::Zero(3, me.num_control_points());
  const opt::SplineView s{me.control_points(), 3, 0.3, 0.0, 3};
  EXPECT_NEAR(term.evaluate(s, g), 0.0, 1e-18);
  // Move the drone off its slot: the cost becomes positive.
  ControlPoints q = me.control_points();
  q.row(2).array() += 1.0;
  EXPECT_GT(term.evaluate(opt::SplineView{q, 3, 0.3, 0.0, 3}, g), 1e-3);
}

TEST(LaplacianFormationCost, APairIsAlwaysInFormation) {
  // N = 2: M_01 = A / sqrt(A A) = 1 whatever the positions.
  std::mt19937 rng(21);
  for (int i = 0; i < 10; ++i) {
    const Vec3List des = random_list(2, rng, 3.0), p = random_list(2, rng, 3.0);
    Vec3 g;
    EXPECT_NEAR(laplacian_formation_distance(p, des, 0, &g), 0.0, 1e-24) << "draw " << i;
    EXPECT_LT(g.norm(), 1e-12) << "draw " << i;
  }
}

TEST(LaplacianFormationCost, UnknownDronesAreLeftOut) {
  const Vec3List des{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {5, 5, 5}};
  std::vector<spline::UniformBSpline> traj;
  for (int j = 0; j < 3; ++j) traj.push_back(line_spline(des[j], Vec3::Zero(), 0.0, 3.0, 0.3));
  LaplacianFormationCost term(des, 0);
  term.set_trajectory(1, &traj[1]);
  term.set_trajectory(2, &traj[2]);  // drone 3 unknown: the triangle is perfect
  ControlPoints g = ControlPoints::Zero(3, traj[0].num_control_points());
  EXPECT_NEAR(term.evaluate(opt::SplineView{traj[0].control_points(), 3, 0.3, 0.0, 0}, g), 0.0, 1e-18);
  term.set_trajectory(2, nullptr);  // only self and one other: a pair is always "in formation"
  EXPECT_NEAR(term.evaluate(opt::SplineView{traj[0].control_points(), 3, 0.3, 0.0, 0}, g), 0.0, 1e-18);
}

TEST(LaplacianFormationCost, RefusesBadConfig) {
  const Vec3List one{{0, 0, 0}};
  const Vec3List dup{{0, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  const Vec3List ok{{0, 0, 0}, {1, 0, 0}};
  auto field_of = [](auto&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field_of([&] { LaplacianFormationCost t(one, 0); }), "LaplacianFormationCost.desired");
  EXPECT_EQ(field_of([&] { LaplacianFormationCost t(dup, 0); }), "LaplacianFormationCost.desired[2]");
  EXPECT_EQ(field_of([&] { LaplacianFormationCost t(ok, 2); }), "LaplacianFormationCost.self");
}
