#include "vcore/spline/fit.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <vector>

#ifdef VCORE_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace vcore::spline {

const char* to_string(FitSolver s) noexcept {
  switch (s) {
    case FitSolver::kEigenLDLT: return "eigen_ldlt";
    case FitSolver::kCholmod: return "cholmod";
  }
  return "?";
}

bool cholmod_available() noexcept {
#ifdef VCORE_HAVE_CHOLMOD
  return true;
#else
  return false;
#endif
}

namespace {

void require_finite(const std::optional<Vec3>& v, const char* field) {
  if (v) require(v->allFinite(), field, v->transpose(), "must be finite");
}

}  // namespace

UniformBSpline fit_waypoints(const Vec3List& waypoints, const FitConfig& c) {
  const int p = c.degree;
  require(p >= 1 && p <= kMaxDegree, "FitConfig.degree", p, "must be in [1, 15]");
  require(std::isfinite(c.knot_span) && c.knot_span > 0.0, "FitConfig.knot_span", c.knot_span,
          "must be finite and > 0");
  require(std::isfinite(c.start_time), "FitConfig.start_time", c.start_time, "must be finite");
  require(waypoints.size() >= 2, "fit_waypoints.waypoints", waypoints.size(), "need at least 2");
  require(c.waypoint_weight > 0.0 && std::isfinite(c.waypoint_weight), "FitConfig.waypoint_weight",
          c.waypoint_weight, "must be finite and > 0");
  require(c.boundary_weight > 0.0 && std::isfinite(c.boundary_weight), "FitConfig.boundary_weight",
          c.boundary_weight, "must be finite and > 0");
  require_finite(c.start_velocity, "FitConfig.start_velocity");
  require_finite(c.start_acceleration, "FitConfig.start_acceleration");
  require_finite(c.end_velocity, "FitConfig.end_velocity");
  require_finite(c.end_acceleration, "FitConfig.end_acceleration");
  for (std::size_t i = 0; i < waypoints.size(); ++i)
    if (!waypoints[i].allFinite())
      throw ConfigError("fit_waypoints.waypoints[" + std::to_string(i) + "]", "must be finite");
  if (c.solver == FitSolver::kCholmod && !cholmod_available())
    throw ConfigError("FitConfig.solver", "cholmod requested but this build has no CHOLMOD");

  const int K = static_cast<int>(waypoints.size()) - 1;
  const int n = K + p;  // control points
  const double dt = c.knot_span;

  std::vector<Eigen::Triplet<double>> trip;
  std::vector<Vec3> rhs;
  trip.reserve((K + 5) * (p + 1));
  rhs.reserve(K + 5);
  double w[kMaxDegree + 1];
  auto add_row = [&](int seg, double x, int order, const Vec3& value, double weight) {
    UniformBSpline::basis(p, x, order, dt, w);
    const int row = static_cast<int>(rhs.size());
    for (int j = 0; j <= p; ++j)
      if (w[j] != 0.0) trip.emplace_back(row, seg + j, weight * w[j]);
    rhs.push_back(weight * value);
  };
  for (int k = 0; k <= K; ++k) {
    const int seg = std::min(k, K - 1);
    add_row(seg, k == K ? 1.0 : 0.0, 0, waypoints[k], c.waypoint_weight);
  }
  // Boundary derivatives: only orders whose derivative is continuous.
  if (c.start_velocity && p >= 2) add_row(0, 0.0, 1, *c.start_velocity, c.boundary_weight);
  if (c.start_acceleration && p >= 3) add_row(0, 0.0, 2, *c.start_acceleration, c.boundary_weight);
  if (c.end_velocity && p >= 2) add_row(K - 1, 1.0, 1, *c.end_velocity, c.boundary_weight);
  if (c.end_acceleration && p >= 3) add_row(K - 1, 1.0, 2, *c.end_acceleration, c.boundary_weight);
  if (static_cast<int>(rhs.size()) < n) {
    // Under-determined: smallest (p+1)-th differences (binomial stencil).
    const double reg = 1e-9;
    for (int i = 0; i + p + 1 <= n - 1; ++i) {
      const int row = static_cast<int>(rhs.size());
      double binom = 1.0;
      for (int j = 0; j <= p + 1; ++j) {
        trip.emplace_back(row, i + j, reg * ((j % 2) ? -binom : binom));
        binom = binom * (p + 1 - j) / (j + 1);
      }
      rhs.push_back(Vec3::Zero());
    }
  }

  const int rows = static_cast<int>(rhs.size());
  Eigen::SparseMatrix<double> A(rows, n);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::MatrixX3d b(rows, 3);
  for (int r = 0; r < rows; ++r) b.row(r) = rhs[r].transpose();
  const Eigen::SparseMatrix<double> AtA = A.transpose() * A;
  const Eigen::MatrixX3d Atb = A.transpose() * b;

  Eigen::MatrixX3d x;
  if (c.solver == FitSolver::kEigenLDLT) {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(AtA);
    if (ldlt.info() != Eigen::Success) throw Error("fit_waypoints: normal equations are singular");
    x = ldlt.solve(Atb);
  } else {
#ifdef VCORE_HAVE_CHOLMOD
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> llt(AtA);
    if (llt.info() != Eigen::Success) throw Error("fit_waypoints: CHOLMOD factorization failed");
    x = llt.solve(Atb);
#endif
  }
  if (!x.allFinite()) throw Error("fit_waypoints: solve produced non-finite control points");
  return UniformBSpline(x.transpose(), p, dt, c.start_time);
}

}  // namespace vcore::spline
