// Law-based tests of module assign: Hungarian against brute force over all
// permutations, ALAS (eq. 12-14) against brute force, invariance of the
// assignment to scaling and translating the positions, the scale clamp.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "vcore/assign.hpp"
#include "vcore/core/error.hpp"

using namespace vcore;
using namespace vcore::assign;

namespace {

struct SizeCase {
  int n;
  unsigned seed;
};
std::ostream& operator<<(std::ostream& os, const SizeCase& c) { return os << "n=" << c.n << " seed=" << c.seed; }

std::vector<SizeCase> size_cases() {
  std::vector<SizeCase> v;
  for (int n = 1; n <= 8; ++n)
    for (unsigned seed : {1u, 2u, 3u}) v.push_back({n, seed * 7919u + static_cast<unsigned>(n)});
  return v;
}

Vec3List random_points(int n, std::mt19937& rng, double scale = 5.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Vec3List pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

// Minimum of sum cost(r, perm[r]) over injective maps rows -> cols (rows <= cols).
double brute_force_min(const Eigen::MatrixXd& c) {
  const int n = static_cast<int>(c.rows()), m = static_cast<int>(c.cols());
  std::vector<int> cols(m);
  std::iota(cols.begin(), cols.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  // Enumerate permutations of all columns; the first n give an injective map.
  do {
    double s = 0.0;
    for (int r = 0; r < n; ++r) s += c(r, cols[r]);
    best = std::min(best, s);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}

// Eq. 12-13 objective for a permutation with the optimal s >= 0 and d.
double alas_objective(const Vec3List& p, const Vec3List& s, const std::vector<int>& phi) {
  const int n = static_cast<int>(p.size());
  Vec3 mp = Vec3::Zero(), ms = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    mp += p[i];
    ms += s[i];
  }
  mp /= n;
  ms /= n;
  double num = 0, den = 0;
  for (int i = 0; i < n; ++i) {
    num += (p[i] - mp).dot(s[phi[i]] - ms);
    den += (s[i] - ms).squaredNorm();
  }
  const double sc = std::max(0.0, num / den);
  const Vec3 d = mp - sc * ms;
  double cost = 0;
  for (int i = 0; i < n; ++i) cost += (p[i] - (sc * s[phi[i]] + d)).squaredNorm();
  return cost;
}

bool is_permutation_of_n(const std::vector<int>& a, int n) {
  std::vector<int> b = a;
  std::sort(b.begin(), b.end());
  for (int i = 0; i < n; ++i)
    if (static_cast<int>(b.size()) != n || b[i] != i) return false;
  return true;
}

class AssignLaws : public ::testing::TestWithParam<SizeCase> {};

}  // namespace

TEST_P(AssignLaws, HungarianMatchesBruteForce) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = u(rng);
  const auto a = solve_assignment(c);
  ASSERT_TRUE(is_permutation_of_n(a, n));
  EXPECT_NEAR(assignment_cost(c, a), brute_force_min(c), 1e-9);
}

TEST_P(AssignLaws, HungarianIntegerCostsWithTies) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, 3);
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = u(rng);
  const auto a = solve_assignment(c);
  ASSERT_TRUE(is_permutation_of_n(a, n));
  EXPECT_DOUBLE_EQ(assignment_cost(c, a), brute_force_min(c));
}

TEST_P(AssignLaws, HungarianRectangular) {
  const auto [n, seed] = GetParam();
  if (n > 6) GTEST_SKIP() << "brute force over (n+2)! too slow";
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  const int m = n + 2;
  Eigen::MatrixXd c(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) c(i, j) = u(rng);
  // rows < cols: every row assigned, distinct columns.
  const auto a = solve_assignment(c);
  ASSERT_EQ(static_cast<int>(a.size()), n);
  std::vector<int> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());
  EXPECT_GE(sorted.front(), 0);
  EXPECT_NEAR(assignment_cost(c, a), brute_force_min(c), 1e-9);
  // rows > cols: the transpose; exactly m - n rows left at -1, same optimum.
  const Eigen::MatrixXd ct = c.transpose();
  const auto at = solve_assignment(ct);
  ASSERT_EQ(static_cast<int>(at.size()), m);
  EXPECT_EQ(std::count(at.begin(), at.end(), -1), m - n);
  EXPECT_NEAR(assignment_cost(ct, at), brute_force_min(c), 1e-9);
}

TEST_P(AssignLaws, AlasMatchesBruteForce) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  const Vec3List p = random_points(n, rng);
  const Vec3List s = random_points(n, rng, 2.0);
  const AlasResult r = alas(p, s, AlasConfig{});
  ASSERT_TRUE(is_permutation_of_n(r.assignment, n));
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do best = std::min(best, alas_objective(p, s, perm));
  while (std::next_permutation(perm.begin(), perm.end()));
  EXPECT_NEAR(r.cost, best, 1e-9 * std::max(1.0, best));
  EXPECT_NEAR(r.cost, alas_objective(p, s, r.assignment), 1e-9 * std::max(1.0, best));
  if (n >= 2) {
    EXPECT_GE(r.scale_unclamped, 0.0);  // the max-correlation assignment never anti-aligns
  }
  for (int i = 0; i < n; ++i)
    EXPECT_LT((r.guide_points[i] - (r.scale * s[r.assignment[i]] + r.translation)).norm(), 1e-12);
}

TEST_P(AssignLaws, AssignmentInvariantToScalingAndTranslatingPositions) {
  const auto [n, seed] = GetParam();
  std::mt19937 rng(seed);
  const Vec3List p = random_points(n, rng);
  const Vec3List s = random_points(n, rng, 2.0);
  std::uniform_real_distribution<double> ua(0.2, 5.0), ub(-100.0, 100.0);
  const double a = ua(rng);
  const Vec3 b(ub(rng), ub(rng), ub(rng));
  Vec3List q;
  for (const auto& x : p) q.push_back(a * x + b);
  const AlasResult r1 = alas(p, s, AlasConfig{});
  const AlasResult r2 = alas(q, s, AlasConfig{});
  EXPECT_EQ(r1.assignment, r2.assignment) << "a=" << a << " b=" << b.transpose();
  if (r1.status == AlasStatus::kOk) {
    EXPECT_NEAR(r2.scale, a * r1.scale, 1e-9 * std::max(1.0, a * r1.scale));
    EXPECT_LT((r2.translation - (a * r1.translation + b)).norm(), 1e-8);
  }
}

TEST_P(AssignLaws, RecoversAScaledShiftedShuffledTemplate) {
  const auto [n, seed] = GetParam();
  if (n < 2) GTEST_SKIP();
  std::mt19937 rng(seed);
  const Vec3List s = random_points(n, rng, 2.0);
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  const double a = 1.7;
  const Vec3 b(3.0, -4.0, 1.0);
  Vec3List p;
  for (int i = 0; i < n; ++i) p.push_back(a * s[perm[i]] + b);
  const AlasResult r = alas(p, s, AlasConfig{});
  EXPECT_EQ(r.status, AlasStatus::kOk);
  EXPECT_EQ(r.assignment, perm);
  EXPECT_NEAR(r.scale, a, 1e-9);
  EXPECT_LT((r.translation - b).norm(), 1e-9);
  EXPECT_NEAR(r.cost, 0.0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Sizes, AssignLaws, ::testing::ValuesIn(size_cases()));

TEST(Alas, ScaleClampHigh) {
  std::mt19937 rng(11);
  const Vec3List s = random_points(6, rng, 1.0);
  Vec3List p;
  for (const auto& x : s) p.push_back(3.0 * x);
  AlasConfig cfg;
  cfg.s_max = 2.0;
  const AlasResult r = alas(p, s, cfg);
  EXPECT_EQ(r.status, AlasStatus::kScaleClampedHigh);
  EXPECT_NEAR(r.scale_unclamped, 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.scale, 2.0);
  // d is re-optimized for the clamped s: the centroids still coincide.
  Vec3 mg = Vec3::Zero(), mp = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    mg += r.guide_points[i];
    mp += p[i];
  }
  EXPECT_LT((mg - mp).norm(), 1e-9);
}

TEST(Alas, ScaleClampLowKeepsSeparation) {
  // Drones bunched together: s* is tiny; min_separation keeps guide points apart.
  const Vec3List s = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(2, 2, 0)};
  Vec3List p;
  for (const auto& x : s) p.push_back(0.1 * x + Vec3(5, 5, 1));
  AlasConfig cfg;
  cfg.min_separation = 1.0;
  const AlasResult r = alas(p, s, cfg);
  EXPECT_EQ(r.status, AlasStatus::kScaleClampedLow);
  EXPECT_NEAR(r.scale_lower, 0.5, 1e-12);
  EXPECT_NEAR(r.scale, 0.5, 1e-12);
  EXPECT_GE(min_pairwise_distance(r.guide_points), 1.0 - 1e-9);
}

TEST(Alas, EmptyScaleRangeSeparationWins) {
  const Vec3List s = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const Vec3List p = s;
  AlasConfig cfg;
  cfg.min_separation = 2.0;  // needs s >= 2
  cfg.s_max = 1.5;
  const AlasResult r = alas(p, s, cfg);
  EXPECT_EQ(r.status, AlasStatus::kScaleRangeEmpty);
  EXPECT_NEAR(r.scale, 2.0, 1e-12);
}

TEST(Alas, DegenerateTemplateAndEmpty) {
  const Vec3List s(3, Vec3(1, 1, 1));
  const Vec3List p = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const AlasResult r = alas(p, s, AlasConfig{});
  EXPECT_EQ(r.status, AlasStatus::kDegenerateTemplate);
  EXPECT_DOUBLE_EQ(r.scale, 1.0);
  EXPECT_TRUE(r.translation.allFinite());
  EXPECT_EQ(alas({}, {}, AlasConfig{}).status, AlasStatus::kEmpty);
  EXPECT_EQ(to_string(AlasStatus::kScaleClampedLow), std::string("scale_clamped_low"));
}

TEST(Alas, InvalidInputThrows) {
  const Vec3List s = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  EXPECT_THROW(alas(s, Vec3List{Vec3(0, 0, 0)}, AlasConfig{}), InvalidArgument);
  AlasConfig bad;
  bad.s_min = 2.0;
  bad.s_max = 1.0;
  try {
    alas(s, s, bad);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "AlasConfig.s_max");
  }
  Eigen::MatrixXd c(2, 2);
  c << 1, std::nan(""), 0, 1;
  EXPECT_THROW(solve_assignment(c), InvalidArgument);
  EXPECT_TRUE(solve_assignment(Eigen::MatrixXd(0, 0)).empty());
}

TEST(Hungarian, ReusedSolverGivesSameAnswers) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  HungarianSolver solver;
  for (int rep = 0; rep < 20; ++rep) {
    const int n = 1 + rep % 7;
    Eigen::MatrixXd c(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) c(i, j) = u(rng);
    EXPECT_EQ(solver.solve(c), solve_assignment(c)) << "rep=" << rep;
  }
}
