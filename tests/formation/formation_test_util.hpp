#pragma once
// Shared helpers of the formation tests.
#include <gtest/gtest.h>

#include <random>

#include "vcore/opt/cost_term.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation::test {

/// Exact straight-line motion p(t) = p0 + v (t - t0) on [t0, t0 + duration]
/// (control points at the Greville abscissae reproduce linear functions).
inline spline::UniformBSpline line_spline(const Vec3& p0, const Vec3& v, double t0, double duration,
                                          double dt = 0.1, int degree = 3) {
  const int segs = std::max(1, static_cast<int>(std::ceil(duration / dt - 1e-9)));
  ControlPoints q(3, segs + degree);
  for (int i = 0; i < q.cols(); ++i) q.col(i) = p0 + v * ((i - 0.5 * (degree - 1)) * dt);
  return spline::UniformBSpline(q, degree, dt, t0);
}

inline ControlPoints random_points(int n, std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Vec3(u(rng), u(rng), u(rng));
  return q;
}

/// Central finite differences of term at s.q vs the analytic gradient on the
/// free control points; returns the largest error relative to max(1, |g|).
inline double gradient_error(const opt::CostTerm& term, const opt::SplineView& s, double h = 1e-6) {
  ControlPoints g = ControlPoints::Zero(3, s.q.cols());
  term.evaluate(s, g);
  ControlPoints q = s.q;
  double worst = 0.0;
  for (int j = s.first_free; j < q.cols(); ++j)
    for (int a = 0; a < 3; ++a) {
      const double x = q(a, j);
      ControlPoints dummy = ControlPoints::Zero(3, q.cols());
      q(a, j) = x + h;
      const double fp = term.evaluate(opt::SplineView{q, s.degree, s.knot_span, s.start_time, s.first_free}, dummy);
      q(a, j) = x - h;
      const double fm = term.evaluate(opt::SplineView{q, s.degree, s.knot_span, s.start_time, s.first_free}, dummy);
      q(a, j) = x;
      const double fd = (fp - fm) / (2.0 * h);
      worst = std::max(worst, std::abs(fd - g(a, j)) / std::max(1.0, std::abs(g(a, j))));
    }
  return worst;
}

}  // namespace vcore::formation::test
