// Laws of vcore's own L-BFGS (include/vcore/opt/lbfgs.hpp): it reaches the
// minimum of smooth problems, its line search steps meet the strong Wolfe
// conditions, it shrinks away from points without a cost, it stops when
// asked, and it refuses bad parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "vcore/opt/lbfgs.hpp"

using namespace vcore::opt;

namespace {

// Extended Rosenbrock: sum over pairs of 100 (x_{2i+1} - x_{2i}^2)^2 + (1 - x_{2i})^2.
double rosenbrock(int n, const double* x, double* g) {
  double f = 0.0;
  for (int i = 0; i + 1 < n; i += 2) {
    const double a = x[i + 1] - x[i] * x[i], b = 1.0 - x[i];
    f += 100.0 * a * a + b * b;
    g[i] = -400.0 * a * x[i] - 2.0 * b;
    g[i + 1] = 200.0 * a;
  }
  return f;
}

std::vector<double> rosenbrock_start(int n) {
  std::vector<double> x(static_cast<std::size_t>(n));
  for (int i = 0; i < n; i += 2) {
    x[static_cast<std::size_t>(i)] = -1.2;
    x[static_cast<std::size_t>(i) + 1] = 1.0;
  }
  return x;
}

auto never = [](int, double) { return false; };

}  // namespace

TEST(Lbfgs, ReachesTheRosenbrockMinimumAtEverySizeAndMemory) {
  for (int n : {2, 10, 64, 100}) {
    for (int m : {1, 4, 16}) {
      std::vector<double> x = rosenbrock_start(n);
      LbfgsParams p;
      p.memory = m;
      p.epsilon = 1e-8;
      p.max_iterations = 20000;
      Lbfgs solver;
      const LbfgsResult r = solver.minimize(n, x.data(), [n](const double* xv, double* g) { return rosenbrock(n, xv, g); },
                                            never, p);
      EXPECT_EQ(r.status, LbfgsStatus::kGradient) << "n " << n << " m " << m << ": " << to_string(r.status);
      EXPECT_LT(r.f, 1e-12) << "n " << n << " m " << m;
      for (double v : x) EXPECT_NEAR(v, 1.0, 1e-5) << "n " << n << " m " << m;
      EXPECT_GE(r.evaluations, r.iterations);
    }
  }
}

TEST(Lbfgs, AcceptedStepsMeetTheStrongWolfeConditions) {
  // Record every evaluation; between two accepted iterates (reported by the
  // stop callback) the last evaluation is the accepted point.
  const int n = 20;
  std::vector<double> x = rosenbrock_start(n);
  struct Eval { std::vector<double> x, g; double f; };
  std::vector<Eval> evals;
  std::vector<std::size_t> accepted{0};
  Lbfgs solver;
  LbfgsParams p;
  p.epsilon = 1e-10;
  const LbfgsResult r = solver.minimize(
      n, x.data(),
      [&](const double* xv, double* g) {
        const double f = rosenbrock(n, xv, g);
        evals.push_back({std::vector<double>(xv, xv + n), std::vector<double>(g, g + n), f});
        return f;
      },
      [&](int, double) {
        accepted.push_back(evals.size() - 1);
        return false;
      },
      p);
  ASSERT_EQ(r.status, LbfgsStatus::kGradient) << to_string(r.status);
  ASSERT_GT(accepted.size(), 10u);
  for (std::size_t k = 1; k < accepted.size(); ++k) {
    const Eval& a = evals[accepted[k - 1]];
    const Eval& b = evals[accepted[k]];
    // The direction is b.x - a.x (up to the step length), so the directional
    // derivatives are g . s.
    double dg0 = 0.0, dg1 = 0.0;
    for (int i = 0; i < n; ++i) {
      const double s = b.x[static_cast<std::size_t>(i)] - a.x[static_cast<std::size_t>(i)];
      dg0 += a.g[static_cast<std::size_t>(i)] * s;
      dg1 += b.g[static_cast<std::size_t>(i)] * s;
    }
    ASSERT_LT(dg0, 0.0) << "iteration " << k << " is not a descent step";
    EXPECT_LE(b.f, a.f + p.ftol * dg0 + 1e-12 * std::abs(a.f)) << "sufficient decrease, iteration " << k;
    EXPECT_LE(std::abs(dg1), p.wolfe * std::abs(dg0) * (1 + 1e-9)) << "curvature, iteration " << k;
  }
}

TEST(Lbfgs, ShrinksAwayFromPointsWithoutACost) {
  // A bowl centred at 3 with no cost beyond x_i > 3.1. The first trial
  // moves a unit length along -g from 2.9: to 3.25, where there is none.
  const int n = 8;
  std::vector<double> x(n, 2.9);
  int infinite = 0;
  auto fg = [&](const double* xv, double* g) {
    double f = 0.0;
    for (int i = 0; i < n; ++i)
      if (xv[i] > 3.1) {
        ++infinite;
        return std::numeric_limits<double>::infinity();
      }
    for (int i = 0; i < n; ++i) {
      const double d = xv[i] - 3.0;
      f += d * d * d * d + d * d;
      g[i] = 4.0 * d * d * d + 2.0 * d;
    }
    return f;
  };
  Lbfgs solver;
  LbfgsParams p;
  p.epsilon = 1e-9;
  const LbfgsResult r = solver.minimize(n, x.data(), fg, never, p);
  EXPECT_TRUE(converged(r.status)) << to_string(r.status);
  EXPECT_GT(infinite, 0) << "the test should visit the region without a cost";
  for (double v : x) EXPECT_NEAR(v, 3.0, 1e-6);
  EXPECT_TRUE(std::isfinite(r.f));
}

TEST(Lbfgs, StopsWhenAskedAndKeepsTheLastIterate) {
  const int n = 10;
  std::vector<double> x = rosenbrock_start(n);
  double f_at_stop = 0.0;
  Lbfgs solver;
  const LbfgsResult r = solver.minimize(
      n, x.data(), [n](const double* xv, double* g) { return rosenbrock(n, xv, g); },
      [&](int k, double f) {
        f_at_stop = f;
        return k == 3;
      });
  EXPECT_EQ(r.status, LbfgsStatus::kCanceled);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(r.f, f_at_stop);
  std::vector<double> g(n);
  EXPECT_DOUBLE_EQ(rosenbrock(n, x.data(), g.data()), r.f) << "x is the iterate the cost belongs to";
}

TEST(Lbfgs, APointWithoutACostAsksWhetherToStop) {
  // Once the cost is gone for good (a spent time budget), the solver asks
  // the stop callback at the first trial without a cost, not after 40.
  const int n = 6;
  std::vector<double> x = rosenbrock_start(n);
  int calls = 0, polls = 0;
  auto fg = [&](const double* xv, double* g) {
    return ++calls > 5 ? std::numeric_limits<double>::infinity() : rosenbrock(n, xv, g);
  };
  Lbfgs solver;
  const LbfgsResult r = solver.minimize(n, x.data(), fg, [&](int, double f) {
    ++polls;
    return !std::isfinite(f) || calls > 5;
  });
  EXPECT_EQ(r.status, LbfgsStatus::kCanceled) << to_string(r.status);
  EXPECT_EQ(calls, 6) << "one evaluation without a cost, then stop";
  EXPECT_TRUE(std::isfinite(r.f));
  std::vector<double> g(n);
  EXPECT_DOUBLE_EQ(rosenbrock(n, x.data(), g.data()), r.f);
  EXPECT_GE(polls, 1);
}

TEST(Lbfgs, MaximumIterationsAndTheRelativeCostTest) {
  const int n = 30;
  Lbfgs solver;
  auto fg = [n](const double* xv, double* g) { return rosenbrock(n, xv, g); };
  {
    std::vector<double> x = rosenbrock_start(n);
    LbfgsParams p;
    p.epsilon = 0.0;
    p.max_iterations = 5;
    const LbfgsResult r = solver.minimize(n, x.data(), fg, never, p);
    EXPECT_EQ(r.status, LbfgsStatus::kMaxIterations);
    EXPECT_EQ(r.iterations, 5);
  }
  {
    // Rosenbrock + 1: the relative decrease tends to 0 at the minimum.
    auto fg1 = [n](const double* xv, double* g) { return 1.0 + rosenbrock(n, xv, g); };
    std::vector<double> x = rosenbrock_start(n);
    LbfgsParams p;
    p.epsilon = 0.0;
    p.past = 3;
    p.delta = 1e-3;
    p.max_iterations = 0;
    const LbfgsResult r = solver.minimize(n, x.data(), fg1, never, p);
    EXPECT_EQ(r.status, LbfgsStatus::kCostStalled) << to_string(r.status);
    EXPECT_TRUE(converged(r.status));
  }
}

TEST(Lbfgs, BadInputIsAStatus) {
  Lbfgs solver;
  double x[2] = {0.0, 0.0};
  auto fg = [](const double* xv, double* g) { return rosenbrock(2, xv, g); };
  LbfgsParams p;
  EXPECT_EQ(solver.minimize(0, x, fg, never, p).status, LbfgsStatus::kInvalid);
  p.memory = 0;
  EXPECT_EQ(solver.minimize(2, x, fg, never, p).status, LbfgsStatus::kInvalid);
  p = {};
  p.wolfe = 1e-5;  // below ftol
  EXPECT_EQ(solver.minimize(2, x, fg, never, p).status, LbfgsStatus::kInvalid);
  p = {};
  auto nan_cost = [](const double*, double* g) {
    g[0] = g[1] = 0.0;
    return std::nan("");
  };
  EXPECT_EQ(solver.minimize(2, x, nan_cost, never, p).status, LbfgsStatus::kInvalid);
  // The minimum itself: nothing to do.
  double one[2] = {1.0, 1.0};
  const LbfgsResult r = solver.minimize(2, one, fg, never, p);
  EXPECT_EQ(r.status, LbfgsStatus::kAlreadyMinimized);
  EXPECT_EQ(r.evaluations, 1);
}
