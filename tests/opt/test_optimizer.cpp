// Laws of the generic optimizer: both backends reach the same minimum of a
// convex problem, fixed points stay fixed, the full objective's gradient
// matches finite differences, bad input is refused.
#include <gtest/gtest.h>

#include <random>

#include "vcore/opt.hpp"

using namespace vcore;
using namespace vcore::opt;

namespace {

ControlPoints noisy_line(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> u(0.0, 0.3);
  ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Vec3(0.3 * i + u(rng), u(rng), 1.0 + u(rng));
  return q;
}

class BothSolvers : public ::testing::TestWithParam<SolverKind> {};

}  // namespace

TEST_P(BothSolvers, ConvexProblemReachesTheMinimumAndKeepsFixedPoints) {
  const int n = 20;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    ControlPoints q = noisy_line(n, seed);
    const ControlPoints q0 = q;
    SmoothnessCost smooth;
    TerminalCost::Target tg;
    tg.position = Vec3(6.0, 1.0, 1.5);
    TerminalCost term(tg);
    std::vector<WeightedTerm> terms{{1.0, &smooth}, {10.0, &term}};
    SolverConfig sc;
    sc.kind = GetParam();
    sc.gradient_tolerance = 1e-6;
    sc.relative_cost_tolerance = 0.0;
    sc.max_iterations = 2000;
    sc.max_evaluations = 5000;
    Optimizer opt(sc);
    const SolveResult r = opt.minimize(q, 3, 0.3, 0.0, 3, 2, terms);
    EXPECT_NE(r.status, SolveStatus::kFailed) << r.detail << " seed " << seed;
    EXPECT_LE(r.cost, r.initial_cost);
    EXPECT_GT(r.evaluations, 0);
    // Fixed head and tail untouched.
    for (int i : {0, 1, 2, n - 2, n - 1}) EXPECT_EQ((q.col(i) - q0.col(i)).norm(), 0.0) << i;
    // At a minimum the free gradient vanishes.
    ControlPoints g;
    const double f = opt.evaluate(q, 3, 0.3, 0.0, 3, 2, terms, g);
    EXPECT_NEAR(f, r.cost, 1e-9 * (1 + f));
    EXPECT_LT(g.norm(), 1e-3) << to_string(GetParam()) << " seed " << seed << " " << r.detail;
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, BothSolvers, ::testing::Values(SolverKind::kLBFGS, SolverKind::kLibLBFGS, SolverKind::kNLoptLBFGS),
                         [](const ::testing::TestParamInfo<SolverKind>& pi) { return std::string(to_string(pi.param)); });

TEST(Optimizer, BackendsAgreeOnTheSameProblem) {
  const int n = 24;
  ControlPoints qa = noisy_line(n, 42), qb = qa;
  SmoothnessCost smooth;
  FeasibilityCost feas(FeasibilityLimits{1.0, 2.0});
  TerminalCost::Target tg;
  tg.position = Vec3(7.0, 0.0, 1.0);
  TerminalCost term(tg);
  std::vector<WeightedTerm> terms{{1.0, &smooth}, {0.1, &feas}, {10.0, &term}};
  SolverConfig a, b;
  a.kind = SolverKind::kLibLBFGS;
  b.kind = SolverKind::kNLoptLBFGS;
  for (SolverConfig* c : {&a, &b}) {
    c->gradient_tolerance = 1e-7;
    c->relative_cost_tolerance = 0.0;
    c->max_iterations = 3000;
    c->max_evaluations = 8000;
  }
  const SolveResult ra = Optimizer(a).minimize(qa, 3, 0.3, 0.0, 3, 0, terms);
  const SolveResult rb = Optimizer(b).minimize(qb, 3, 0.3, 0.0, 3, 0, terms);
  EXPECT_NEAR(ra.cost, rb.cost, 1e-4 * (1.0 + ra.cost)) << ra.detail << " / " << rb.detail;
}

TEST(Optimizer, WeightedObjectiveGradientMatchesFiniteDifferences) {
  const int n = 16;
  ControlPoints q = noisy_line(n, 3);
  SmoothnessCost smooth;
  FeasibilityCost feas(FeasibilityLimits{0.8, 1.5});
  ObstacleCost obs(0.5);
  obs.reset(n);
  for (int i = 4; i < 9; ++i) obs.add_anchor(i, Anchor{q.col(i) + Vec3(0, 0.2, 0), Vec3(0, -1, 0)});
  std::vector<WeightedTerm> terms{{1.0, &smooth}, {0.1, &feas}, {0.5, &obs}};
  Optimizer opt;
  ControlPoints g;
  opt.evaluate(q, 3, 0.3, 0.0, 3, 1, terms, g);
  const double h = 1e-6;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      ControlPoints qp = q, qm = q, dummy;
      qp(k, i) += h;
      qm(k, i) -= h;
      const double fd = (opt.evaluate(qp, 3, 0.3, 0.0, 3, 1, terms, dummy) -
                         opt.evaluate(qm, 3, 0.3, 0.0, 3, 1, terms, dummy)) / (2 * h);
      if (i < 3 || i >= n - 1) EXPECT_EQ(g(k, i), 0.0) << "fixed point " << i;
      else EXPECT_NEAR(g(k, i), fd, 1e-5 * (1 + std::abs(fd))) << "i=" << i << " k=" << k;
    }
}

TEST(Optimizer, BadInputIsAStatusNotACrash) {
  Optimizer opt;
  SmoothnessCost smooth;
  std::vector<WeightedTerm> terms{{1.0, &smooth}};
  ControlPoints q = noisy_line(10, 1);
  EXPECT_EQ(opt.minimize(q, 3, 0.0, 0.0, 3, 0, terms).status, SolveStatus::kFailed);
  EXPECT_EQ(opt.minimize(q, 0, 0.3, 0.0, 3, 0, terms).status, SolveStatus::kFailed);
  ControlPoints bad = q;
  bad(1, 5) = std::nan("");
  EXPECT_EQ(opt.minimize(bad, 3, 0.3, 0.0, 3, 0, terms).status, SolveStatus::kFailed);
  std::vector<WeightedTerm> neg{{-1.0, &smooth}};
  EXPECT_EQ(opt.minimize(q, 3, 0.3, 0.0, 3, 0, neg).status, SolveStatus::kFailed);
  // Everything fixed: nothing to do, converged.
  EXPECT_EQ(opt.minimize(q, 3, 0.3, 0.0, 6, 4, terms).status, SolveStatus::kConverged);
}

TEST(SolverConfig, InvalidFieldsAreNamed) {
  auto field_of = [](SolverConfig c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string();
  };
  SolverConfig c;
  EXPECT_EQ(field_of(c), "");
  c.memory = 0;
  EXPECT_EQ(field_of(c), "SolverConfig.memory");
  c = {};
  c.max_iterations = 0;
  EXPECT_EQ(field_of(c), "SolverConfig.max_iterations");
  c = {};
  c.gradient_tolerance = std::nan("");
  EXPECT_EQ(field_of(c), "SolverConfig.gradient_tolerance");
  c = {};
  c.max_seconds = -1;
  EXPECT_EQ(field_of(c), "SolverConfig.max_seconds");
  EXPECT_THROW(Optimizer{c}, ConfigError);
}
