#include "vcore/formation/laplacian_cost.hpp"

#include <cmath>
#include <string>

namespace vcore::formation {

namespace {

constexpr double kTinyDegree = 1e-12;  // m^2: below it the graph is degenerate

/// M_ab = A_ab / sqrt(D_a D_b) (zero diagonal) and D over the first n
/// columns of P. False when a degree vanishes.
bool normalized_weights(const ControlPoints& P, int n, Eigen::MatrixXd& M, Eigen::VectorXd& D) {
  for (int a = 0; a < n; ++a) {
    M(a, a) = 0.0;
    for (int b = a + 1; b < n; ++b) M(a, b) = M(b, a) = (P.col(a) - P.col(b)).squaredNorm();
  }
  for (int a = 0; a < n; ++a) {
    double sum = 0.0;
    for (int b = 0; b < n; ++b) sum += M(a, b);
    if (!(sum > kTinyDegree)) return false;
    D(a) = sum;
  }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) M(a, b) = M(b, a) = M(a, b) / std::sqrt(D(a) * D(b));
  return true;
}

/// f = sum_{a != b} (M - Md)_ab^2 with the actual M, D computed from P;
/// adds df/dp_s into *grad when not null. Uses S as scratch.
double formation_distance(const ControlPoints& P, int n, int s, const Eigen::MatrixXd& Md,
                          Eigen::MatrixXd& M, Eigen::VectorXd& D, Eigen::VectorXd& S, Vec3* grad) {
  if (!normalized_weights(P, n, M, D)) return 0.0;
  double f = 0.0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const double e = M(a, b) - Md(a, b);
      f += 2.0 * e * e;
    }
  if (grad == nullptr) return f;
  // G_ab = 2 (M - Md)_ab; S_a = sum_b G_ab M_ab.
  for (int a = 0; a < n; ++a) {
    double sum = 0.0;
    for (int b = 0; b < n; ++b) sum += 2.0 * (M(a, b) - Md(a, b)) * M(a, b);
    S(a) = sum;
  }
  Vec3 g = Vec3::Zero();
  for (int j = 0; j < n; ++j) {
    if (j == s) continue;
    const double G = 2.0 * (M(s, j) - Md(s, j));
    const double df_dw = 2.0 * G / std::sqrt(D(s) * D(j)) - S(s) / D(s) - S(j) / D(j);
    g += df_dw * 2.0 * (P.col(s) - P.col(j));
  }
  *grad += g;
  return f;
}

}  // namespace

LaplacianFormationCost::LaplacianFormationCost(const Vec3List& desired, DroneId self,
                                               const LaplacianFormationConfig& config)
    : self_(self), config_(config) {
  const int n = static_cast<int>(desired.size());
  require(n >= 2, "LaplacianFormationCost.desired", n, "need at least 2 drones");
  require(self >= 0 && self < n, "LaplacianFormationCost.self", self, "must index the desired formation");
  desired_.resize(3, n);
  for (int i = 0; i < n; ++i) {
    if (!desired[i].allFinite())
      throw ConfigError("LaplacianFormationCost.desired[" + std::to_string(i) + "]", "must be finite");
    desired_.col(i) = desired[i];
  }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if ((desired_.col(a) - desired_.col(b)).squaredNorm() < kTinyDegree)
        throw ConfigError("LaplacianFormationCost.desired[" + std::to_string(b) + "]",
                          "coincides with desired[" + std::to_string(a) + "]");
  others_.assign(n, nullptr);
  p_.resize(3, n);
  pd_.resize(3, n);
  m_.resize(n, n);
  md_.resize(n, n);
  d_.resize(n);
  dd_.resize(n);
  s_.resize(n);
  active_.reserve(n);
}

void LaplacianFormationCost::set_trajectory(DroneId j, const spline::UniformBSpline* trajectory) noexcept {
  if (j < 0 || j >= size() || j == self_) return;
  others_[static_cast<std::size_t>(j)] = trajectory;
}

double LaplacianFormationCost::evaluate(const opt::SplineView& s, ControlPoints& gradient) const {
  // Active set: self first, then every drone with a known trajectory.
  active_.clear();
  active_.push_back(self_);
  for (int j = 0; j < size(); ++j)
    if (j != self_ && others_[static_cast<std::size_t>(j)] != nullptr && !others_[static_cast<std::size_t>(j)]->empty())
      active_.push_back(j);
  const int n = static_cast<int>(active_.size());
  if (n < 2) return 0.0;
  for (int a = 0; a < n; ++a) pd_.col(a) = desired_.col(active_[a]);
  if (!normalized_weights(pd_, n, md_, dd_)) return 0.0;

  const double w = config_.scale_by_knot_span ? s.knot_span : 1.0;
  const double half_p = 0.5 * (s.degree - 1);
  const int cols = static_cast<int>(s.q.cols());
  double cost = 0.0;
  for (int k = std::max(0, s.first_free); k < cols; ++k) {
    const double t = s.start_time + (k - half_p) * s.knot_span;  // control_point_time(k)
    p_.col(0) = s.q.col(k);
    for (int a = 1; a < n; ++a) p_.col(a) = others_[static_cast<std::size_t>(active_[a])]->position(t);
    Vec3 g = Vec3::Zero();
    const double f = formation_distance(p_, n, 0, md_, m_, d_, s_, &g);
    if (!std::isfinite(f) || !g.allFinite()) continue;
    cost += w * f;
    gradient.col(k) += w * g;
  }
  return cost;
}

double laplacian_formation_distance(const Vec3List& positions, const Vec3List& desired, DroneId self,
                                    Vec3* grad_self) {
  const int n = static_cast<int>(positions.size());
  if (static_cast<int>(desired.size()) != n || n < 2 || self < 0 || self >= n)
    throw InvalidArgument("laplacian_formation_distance: need N >= 2 positions and desired of equal size, 0 <= self < N");
  ControlPoints P(3, n), Pd(3, n);
  for (int i = 0; i < n; ++i) {
    P.col(i) = positions[i];
    Pd.col(i) = desired[i];
  }
  Eigen::MatrixXd M(n, n), Md(n, n);
  Eigen::VectorXd D(n), Dd(n), S(n);
  if (grad_self) grad_self->setZero();
  if (!normalized_weights(Pd, n, Md, Dd)) return 0.0;
  return formation_distance(P, n, self, Md, M, D, S, grad_self);
}

}  // namespace vcore::formation
