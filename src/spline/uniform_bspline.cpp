#include "vcore/spline/uniform_bspline.hpp"

#include <array>

namespace vcore::spline {

void UniformBSpline::basis(int degree, double x, int order, double dt, double* weights_out) {
  // Evaluate de Boor on unit control points: weight j = curve value when
  // Q_j = e and all others are zero. O(p^3), used only for assembling fits.
  const int m = degree + 1;
  for (int j = 0; j < m; ++j) {
    Eigen::Matrix<double, 3, kMaxDegree + 1> d = Eigen::Matrix<double, 3, kMaxDegree + 1>::Zero();
    d(0, j) = 1.0;
    if (order > degree) {
      weights_out[j] = 0.0;
      continue;
    }
    for (int r = 0; r < order; ++r)
      for (int i = 0; i < m - 1 - r; ++i) d.col(i) = (d.col(i + 1) - d.col(i)) / dt;
    weights_out[j] = de_boor(d, degree - order, x)(0);
  }
}

double UniformBSpline::arc_length(double t_a, double t_b) const {
  if (empty()) return 0.0;
  t_a = std::clamp(t_a, start_time(), end_time());
  t_b = std::clamp(t_b, start_time(), end_time());
  if (t_b <= t_a) return 0.0;
  static constexpr std::array<double, 5> kX = {0.0, -0.5384693101056831, 0.5384693101056831,
                                               -0.9061798459386640, 0.9061798459386640};
  static constexpr std::array<double, 5> kW = {0.5688888888888889, 0.4786286704993665,
                                               0.4786286704993665, 0.2369268850561891,
                                               0.2369268850561891};
  double length = 0.0;
  double a = t_a;
  while (a < t_b) {
    // Integrate piecewise over whole knot intervals (the speed is smooth inside).
    const double seg_end = t0_ + (std::floor((a - t0_) / dt_ + 1e-12) + 1.0) * dt_;
    const double b = std::min(seg_end, t_b);
    const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
    for (int i = 0; i < 5; ++i) length += kW[i] * half * velocity(mid + half * kX[i]).norm();
    a = b;
  }
  return length;
}

double UniformBSpline::max_control_velocity() const {
  double v = 0.0;
  for (int i = 0; i + 1 < q_.cols(); ++i) v = std::max(v, ((q_.col(i + 1) - q_.col(i)) / dt_).cwiseAbs().maxCoeff());
  return v;
}

double UniformBSpline::max_control_acceleration() const {
  double a = 0.0;
  for (int i = 0; i + 2 < q_.cols(); ++i)
    a = std::max(a, ((q_.col(i + 2) - 2.0 * q_.col(i + 1) + q_.col(i)) / (dt_ * dt_)).cwiseAbs().maxCoeff());
  return a;
}

}  // namespace vcore::spline
