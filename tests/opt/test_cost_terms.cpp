// Gradient laws of every cost term of module opt (eq. 3, 6): the analytic
// gradient equals central finite differences at random seeded points, for
// several degrees and knot spans; plus the penalty shapes.
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <random>

#include "vcore/opt.hpp"

using namespace vcore;
using namespace vcore::opt;

namespace {

struct GradCase {
  std::string term;
  int degree;
  double dt;
  unsigned seed;
};
std::ostream& operator<<(std::ostream& os, const GradCase& c) {
  return os << c.term << " degree=" << c.degree << " dt=" << c.dt << " seed=" << c.seed;
}

ControlPoints random_walk(int n, std::mt19937& rng, double step) {
  std::normal_distribution<double> u(0.0, step);
  ControlPoints q(3, n);
  q.col(0) = Vec3(u(rng), u(rng), 1.0 + u(rng));
  for (int i = 1; i < n; ++i) q.col(i) = q.col(i - 1) + Vec3(step + u(rng), u(rng), u(rng));
  return q;
}

/// Owns one term configured so that it is active at the random point.
struct TermFixture {
  std::unique_ptr<CostTerm> term;
  std::vector<Neighbour> neighbours;
};

TermFixture make_term(const GradCase& c, const ControlPoints& q, std::mt19937& rng) {
  TermFixture f;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = static_cast<int>(q.cols());
  if (c.term == "smoothness") {
    f.term = std::make_unique<SmoothnessCost>(std::min(3, c.degree + 2));
  } else if (c.term == "feasibility") {
    // Limits low enough that many parts are active, but not all.
    FeasibilityLimits lim{0.6 / c.dt, 0.5 / (c.dt * c.dt), 1.0 / (c.dt * c.dt * c.dt)};
    f.term = std::make_unique<FeasibilityCost>(lim);
  } else if (c.term == "obstacle") {
    auto t = std::make_unique<ObstacleCost>(0.5);
    t->reset(n);
    for (int i = 0; i < n; ++i) {
      const int k = i % 3;  // 0, 1 or 2 anchors
      for (int a = 0; a < k; ++a) {
        Vec3 v(u(rng), u(rng), u(rng));
        v.normalize();
        // Signed distances spread over both penalty pieces and the free side.
        const double d = 1.2 * u(rng) - 0.3;
        t->add_anchor(i, Anchor{q.col(i) - d * v + 0.01 * Vec3(u(rng), u(rng), u(rng)).cross(v), v});
      }
    }
    f.term = std::move(t);
  } else if (c.term == "reciprocal") {
    ReciprocalCost::Config rc;
    rc.clearance = 1.0;
    rc.check_fraction = 1.0;
    auto t = std::make_unique<ReciprocalCost>(rc);
    // Neighbours: the same path shifted by less than the clearance.
    for (int k = 0; k < 3; ++k) {
      ControlPoints qn = q;
      const Vec3 shift(0.4 * u(rng), 0.4 * u(rng), 0.6 * u(rng));
      qn.colwise() += shift;
      f.neighbours.push_back(Neighbour{k + 1, spline::UniformBSpline(qn, c.degree, c.dt * 1.1, 0.05)});
    }
    t->set_neighbours(&f.neighbours);
    f.term = std::move(t);
  } else if (c.term == "altitude") {
    // A band around the middle of the walk: points below and above it.
    AltitudeCost::Limits l;
    l.z_min = q.row(2).mean() - 0.1;
    l.z_max = l.z_min + 0.5;
    l.margin = 0.1;
    f.term = std::make_unique<AltitudeCost>(l);
  } else if (c.term == "terminal") {
    TerminalCost::Target tg;
    tg.position = q.col(n - 1) + Vec3(u(rng), u(rng), u(rng));
    tg.velocity = Vec3(u(rng), u(rng), u(rng));
    tg.position_weight = 1.0;
    tg.velocity_weight = 0.7;
    tg.acceleration_weight = 0.3;
    f.term = std::make_unique<TerminalCost>(tg);
  }
  return f;
}

class CostGradient : public ::testing::TestWithParam<GradCase> {};

}  // namespace

TEST_P(CostGradient, MatchesCentralDifferences) {
  const GradCase c = GetParam();
  std::mt19937 rng(c.seed);
  const int n = 14;
  for (int trial = 0; trial < 5; ++trial) {
    ControlPoints q = random_walk(n, rng, 0.4);
    TermFixture f = make_term(c, q, rng);
    ASSERT_TRUE(f.term) << c;
    const SplineView view{q, c.degree, c.dt, 0.0, 0};
    ControlPoints g = ControlPoints::Zero(3, n);
    const double cost = f.term->evaluate(view, g);
    EXPECT_TRUE(std::isfinite(cost));
    EXPECT_GE(cost, 0.0);
    // The term *adds* into the gradient: evaluating onto ones gives ones + g.
    ControlPoints g1 = ControlPoints::Ones(3, n);
    f.term->evaluate(view, g1);
    EXPECT_LT((g1 - ControlPoints::Ones(3, n) - g).cwiseAbs().maxCoeff(), 1e-12) << c;

    const double h = 1e-6;
    double max_err = 0.0, scale = 1.0;
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        ControlPoints qp = q, qm = q;
        qp(k, i) += h;
        qm(k, i) -= h;
        ControlPoints dummy = ControlPoints::Zero(3, n);
        const double fp = f.term->evaluate(SplineView{qp, c.degree, c.dt, 0.0, 0}, dummy);
        const double fm = f.term->evaluate(SplineView{qm, c.degree, c.dt, 0.0, 0}, dummy);
        const double fd = (fp - fm) / (2 * h);
        max_err = std::max(max_err, std::abs(fd - g(k, i)));
        scale = std::max(scale, std::abs(g(k, i)));
      }
    EXPECT_LT(max_err, 1e-5 * scale) << c << " trial " << trial << " cost " << cost;
    EXPECT_GT(g.cwiseAbs().maxCoeff(), 0.0) << c << ": term inactive at the test point";
  }
}

namespace {
std::vector<GradCase> grad_cases() {
  std::vector<GradCase> out;
  unsigned seed = 11;
  for (const char* t : {"smoothness", "feasibility", "obstacle", "reciprocal", "terminal", "altitude"})
    for (int p : {2, 3, 5})
      for (double dt : {0.1, 0.3}) out.push_back({t, p, dt, seed++});
  return out;
}
}  // namespace

INSTANTIATE_TEST_SUITE_P(AllTerms, CostGradient, ::testing::ValuesIn(grad_cases()),
                         [](const ::testing::TestParamInfo<GradCase>& pi) {
                           return pi.param.term + "_p" + std::to_string(pi.param.degree) + "_dt" +
                                  std::to_string(static_cast<int>(pi.param.dt * 10)) + "_s" +
                                  std::to_string(pi.param.seed);
                         });

TEST(ObstacleCost, PenaltyIsC2AtTheJoins) {
  const double sf = 0.5;
  for (double c0 : {0.0, sf}) {
    const double d0 = sf - c0;
    double dl, dr;
    const double fl = ObstacleCost::penalty(d0 + 1e-7, sf, &dl), fr = ObstacleCost::penalty(d0 - 1e-7, sf, &dr);
    EXPECT_NEAR(fl, fr, 1e-6) << "c=" << c0;
    EXPECT_NEAR(dl, dr, 1e-6) << "c=" << c0;
    // Second derivative from differences of the first.
    double a, b, c2, d2;
    ObstacleCost::penalty(d0 + 2e-5, sf, &a);
    ObstacleCost::penalty(d0 + 1e-5, sf, &b);
    ObstacleCost::penalty(d0 - 1e-5, sf, &c2);
    ObstacleCost::penalty(d0 - 2e-5, sf, &d2);
    EXPECT_NEAR((a - b) / 1e-5, (c2 - d2) / 1e-5, 1e-3) << "c=" << c0;
  }
  EXPECT_EQ(ObstacleCost::penalty(0.6, sf), 0.0);
  EXPECT_NEAR(ObstacleCost::penalty(0.25, sf), 0.25 * 0.25 * 0.25, 1e-15);
  // Deep inside: grows quadratically, monotone.
  EXPECT_GT(ObstacleCost::penalty(-1.0, sf), ObstacleCost::penalty(-0.5, sf));
}

TEST(FeasibilityCost, ZeroWithinLimitsPositiveBeyond) {
  ControlPoints q(3, 8);
  for (int i = 0; i < 8; ++i) q.col(i) = Vec3(0.3 * i, 0, 1);  // 1 m/s at dt 0.3
  FeasibilityCost f(FeasibilityLimits{2.0, 3.0, 100.0});
  ControlPoints g = ControlPoints::Zero(3, 8);
  EXPECT_EQ(f.evaluate(SplineView{q, 3, 0.3, 0, 0}, g), 0.0);
  f.set_limits(FeasibilityLimits{0.5, 3.0, 100.0});
  EXPECT_GT(f.evaluate(SplineView{q, 3, 0.3, 0, 0}, g), 0.0);
  EXPECT_THROW(f.set_limits(FeasibilityLimits{0.0, 3.0, 1.0}), ConfigError);
  EXPECT_THROW(f.set_limits(FeasibilityLimits{1.0, std::nan(""), 1.0}), ConfigError);
  try {
    f.set_limits(FeasibilityLimits{1.0, -3.0, 1.0});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "FeasibilityLimits.max_acc");
  }
}

TEST(ReciprocalCost, OnlyFirstFractionAndEllipsoid) {
  // A neighbour sitting on our path: points beyond 2/3 get no gradient.
  ControlPoints q(3, 12);
  for (int i = 0; i < 12; ++i) q.col(i) = Vec3(0.0, 0.0, 1.0);
  ControlPoints qn = q;
  qn.colwise() += Vec3(0.3, 0.0, 0.0);
  std::vector<Neighbour> nb{{7, spline::UniformBSpline(qn, 3, 0.3, 0.0)}};
  ReciprocalCost r;
  r.set_neighbours(&nb);
  ControlPoints g = ControlPoints::Zero(3, 12);
  const double c = r.evaluate(SplineView{q, 3, 0.3, 0.0, 0}, g);
  EXPECT_GT(c, 0.0);
  for (int i = 0; i < 12; ++i) {
    if (i < 8) EXPECT_GT(g.col(i).norm(), 0.0) << i;
    else EXPECT_EQ(g.col(i).norm(), 0.0) << i;
  }
  // Vertical offsets count half: 1.5 m above is within 1 m clearance (1.5/2 = 0.75).
  ControlPoints qz = q;
  qz.colwise() += Vec3(0.0, 0.0, 1.5);
  std::vector<Neighbour> nz{{7, spline::UniformBSpline(qz, 3, 0.3, 0.0)}};
  r.set_neighbours(&nz);
  g.setZero();
  EXPECT_NEAR(r.evaluate(SplineView{q, 3, 0.3, 0.0, 0}, g), 8 * 0.25 * 0.25, 1e-12);
}

// J_w skips neighbours whose positions stay out of reach of the control
// points' box: the cost and the gradient must be those of the definition
// (every free control point against every neighbour), bit for bit.
TEST(ReciprocalCost, GivesTheDefinitionsCostAndGradientWithFarNeighboursSkipped) {
  std::mt19937 rng(1217);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int near_cases = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 6 + static_cast<int>(std::abs(u(rng)) * 14);
    const double dt = 0.2 + 0.3 * std::abs(u(rng)), t0 = 3.0 * u(rng);
    ControlPoints q(3, n);
    Vec3 x(u(rng), u(rng), 1.0);
    for (int i = 0; i < n; ++i) q.col(i) = x += Vec3(0.4 + 0.2 * u(rng), 0.3 * u(rng), 0.1 * u(rng));
    std::vector<Neighbour> nbs;
    const int m = static_cast<int>(std::abs(u(rng)) * 25);
    for (int k = 0; k < m; ++k) {
      ControlPoints qn(3, 8);
      Vec3 y(6.0 * u(rng), 6.0 * u(rng), 1.0 + u(rng));
      for (int i = 0; i < 8; ++i) qn.col(i) = y += Vec3(0.4 * u(rng), 0.4 * u(rng), 0.1 * u(rng));
      nbs.push_back({static_cast<DroneId>(k), spline::UniformBSpline(qn, 3, 0.3, t0 + u(rng)), 0.3 * std::abs(u(rng))});
    }
    ReciprocalCost::Config rc;
    rc.z_scale = 1.0 + 2.0 * std::abs(u(rng));
    ReciprocalCost r(rc);
    r.set_neighbours(&nbs);
    const int first_free = 3;
    ControlPoints g = ControlPoints::Zero(3, n);
    const double c = r.evaluate(SplineView{q, 3, dt, t0, first_free}, g);
    // The definition.
    const int last = std::min(n, static_cast<int>(std::ceil(rc.check_fraction * n)));
    const double iz2 = 1.0 / (rc.z_scale * rc.z_scale);
    double cr = 0.0;
    ControlPoints gr = ControlPoints::Zero(3, n);
    for (int i = first_free; i < last; ++i)
      for (const Neighbour& nb : nbs) {
        const double t = t0 + (i - 1.0) * dt;
        const Vec3 diff = q.col(i) - nb.trajectory.position(t);
        const double d2 = diff.x() * diff.x() + diff.y() * diff.y() + diff.z() * diff.z() * iz2;
        const double C = rc.clearance + nb.margin;
        if (d2 >= C * C) continue;
        const double d = std::sqrt(d2), e = C - d;
        cr += e * e;
        if (d > 1e-12) gr.col(i) += -2.0 * e * Vec3(diff.x() / d, diff.y() / d, diff.z() * iz2 / d);
      }
    ASSERT_EQ(c, cr) << "trial " << trial;
    ASSERT_EQ(g, gr) << "trial " << trial;
    near_cases += cr > 0.0;
  }
  EXPECT_GT(near_cases, 30);  // neighbours within reach were part of it
}

TEST(AltitudeCost, ZeroInsideTheBandAndPushesInward) {
  AltitudeCost a(AltitudeCost::Limits{0.0, 3.0, 0.3});
  ControlPoints q(3, 6);
  for (int i = 0; i < 6; ++i) q.col(i) = Vec3(i, 0, 1.5);
  ControlPoints g = ControlPoints::Zero(3, 6);
  EXPECT_EQ(a.evaluate(SplineView{q, 3, 0.3, 0.0, 0}, g), 0.0);
  EXPECT_EQ(g.cwiseAbs().maxCoeff(), 0.0);
  q(2, 4) = 0.1;  // 0.2 below the floor's margin
  q(2, 5) = 2.9;  // 0.2 above the ceiling's margin
  const double c = a.evaluate(SplineView{q, 3, 0.3, 0.0, 0}, g);
  EXPECT_NEAR(c, 2 * 0.2 * 0.2, 1e-12);
  EXPECT_LT(g(2, 4), 0.0);  // descending the cost raises it
  EXPECT_GT(g(2, 5), 0.0);  // and lowers this one
  // Fixed points (first_free) get no gradient.
  ControlPoints g2 = ControlPoints::Zero(3, 6);
  a.evaluate(SplineView{q, 3, 0.3, 0.0, 5}, g2);
  EXPECT_EQ(g2(2, 4), 0.0);
  EXPECT_GT(g2(2, 5), 0.0);
}

TEST(AltitudeCost, InvalidLimitsAreNamed) {
  auto field_of = [](AltitudeCost::Limits l) {
    try {
      AltitudeCost a(l);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string();
  };
  EXPECT_EQ(field_of({-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), 0.3}), "");
  EXPECT_EQ(field_of({std::nan(""), 3.0, 0.3}), "AltitudeCost.z_min");
  EXPECT_EQ(field_of({0.0, std::nan(""), 0.3}), "AltitudeCost.z_max");
  EXPECT_EQ(field_of({2.0, 1.0, 0.3}), "AltitudeCost.z_max");
  EXPECT_EQ(field_of({0.0, 3.0, -0.1}), "AltitudeCost.margin");
}
