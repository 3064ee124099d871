#pragma once
/// @file uniform_bspline.hpp
/// Uniform B-splines in R^3 (paper section II-A, following EGO-Swarm).
///
/// Convention. A spline of degree p has n = N - 1 >= p control points
/// Q_0..Q_n (columns of a 3 x N matrix), knot span dt and knots
///   t_m = t_0 + (m - p) dt,  m = 0 .. n + p + 1,
/// so the valid time domain is [t_0, t_0 + (N - p) dt] (N - p segments).
/// Segment k (t in [t_0 + k dt, t_0 + (k+1) dt]) depends on Q_k .. Q_{k+p}.
/// The r-th derivative is again a uniform spline of degree p - r with the
/// same t_0 and dt, control points the r-th differences of Q divided by dt^r.
#include <algorithm>
#include <cassert>
#include <cmath>

#include "vcore/core/error.hpp"
#include "vcore/core/types.hpp"

namespace vcore::spline {

/// Highest supported degree (fixed-size evaluation buffers).
inline constexpr int kMaxDegree = 15;

class UniformBSpline {
 public:
  UniformBSpline() = default;

  /// @param control_points 3 x N, N >= degree + 1, all finite.
  /// @param degree p in [1, kMaxDegree].
  /// @param knot_span dt > 0 [s].
  /// @param start_time t_0 [s], start of the valid domain (shared clock).
  /// @throws ConfigError naming the offending argument.
  UniformBSpline(ControlPoints control_points, int degree, double knot_span, double start_time = 0.0)
      : q_(std::move(control_points)), p_(degree), dt_(knot_span), t0_(start_time) {
    validate();
  }

  int degree() const noexcept { return p_; }
  double knot_span() const noexcept { return dt_; }
  double start_time() const noexcept { return t0_; }
  double end_time() const noexcept { return t0_ + duration(); }
  /// Length of the valid time domain: (N - p) dt [s].
  double duration() const noexcept { return empty() ? 0.0 : num_segments() * dt_; }
  int num_control_points() const noexcept { return static_cast<int>(q_.cols()); }
  int num_segments() const noexcept { return empty() ? 0 : num_control_points() - p_; }
  bool empty() const noexcept { return q_.cols() == 0; }

  const ControlPoints& control_points() const noexcept { return q_; }
  /// Mutable access (for optimizers); the column count must not change.
  ControlPoints& control_points_mutable() noexcept { return q_; }
  Vec3 control_point(int i) const { return q_.col(i); }

  /// Shift the whole curve in time (the new domain starts at `t`).
  void set_start_time(double t) {
    require(std::isfinite(t), "UniformBSpline.start_time", t, "must be finite");
    t0_ = t;
  }

  /// Change the knot span keeping the control points: the same path flown
  /// with speeds scaled by old/new (section II-C: dt' = dt v_max / v_des).
  void set_knot_span(double dt) {
    require(std::isfinite(dt) && dt > 0.0, "UniformBSpline.knot_span", dt, "must be finite and > 0");
    dt_ = dt;
  }

  /// Position at time t [m]; t is clamped to the valid domain.
  Vec3 position(double t) const { return derivative(t, 0); }
  Vec3 velocity(double t) const { return derivative(t, 1); }
  Vec3 acceleration(double t) const { return derivative(t, 2); }
  Vec3 jerk(double t) const { return derivative(t, 3); }

  /// r-th time derivative at t (r = 0 position). Zero for r > degree.
  /// t is clamped to [start_time, end_time]. No allocation.
  Vec3 derivative(double t, int order) const {
    assert(!empty());
    if (order > p_) return Vec3::Zero();
    int k;
    double x;
    locate(t, k, x);
    Eigen::Matrix<double, 3, kMaxDegree + 1> d;
    const int m = p_ + 1;
    // Column by column: a block copy of dynamic width becomes a memcpy
    // call, which cost more than the evaluation (neighbour checks make
    // millions of these a second at N = 64).
    for (int j = 0; j < m; ++j) d.col(j) = q_.col(k + j);
    // Differencing: control points of the order-th derivative spline.
    const double inv_dt = 1.0 / dt_;
    for (int r = 0; r < order; ++r)
      for (int j = 0; j < m - 1 - r; ++j) d.col(j) = (d.col(j + 1) - d.col(j)) * inv_dt;
    return de_boor(d, p_ - order, x);
  }

  /// The derivative spline (degree p - 1, same start time and knot span).
  /// @throws InvalidArgument when degree() == 1 (degree 0 is not represented).
  UniformBSpline derivative_spline() const {
    if (p_ < 2) throw InvalidArgument("UniformBSpline::derivative_spline: degree must be >= 2");
    ControlPoints d = (q_.rightCols(q_.cols() - 1) - q_.leftCols(q_.cols() - 1)) / dt_;
    return UniformBSpline(std::move(d), p_ - 1, dt_, t0_);
  }

  /// Time at which control point i has its largest influence:
  /// t_0 + (i - (p - 1) / 2) dt (for cubic splines: t_0 + (i - 1) dt).
  double control_point_time(int i) const noexcept { return t0_ + (i - 0.5 * (p_ - 1)) * dt_; }

  /// Arc length between t_a and t_b (clamped to the domain), by 5-point
  /// Gauss-Legendre quadrature on every segment piece [m].
  double arc_length(double t_a, double t_b) const;
  double arc_length() const { return arc_length(start_time(), end_time()); }

  /// Largest per-axis |velocity| and |acceleration| of the control polygon
  /// (a bound on the curve's, by the convex-hull property) [m/s, m/s^2].
  double max_control_velocity() const;
  double max_control_acceleration() const;

  /// Evaluate the basis weights of the p+1 control points of a segment at
  /// local coordinate x in [0,1] for the given derivative order (units 1/dt^r).
  static void basis(int degree, double x, int order, double dt, double* weights_out);

 private:
  void validate() const {
    require(p_ >= 1 && p_ <= kMaxDegree, "UniformBSpline.degree", p_, "must be in [1, 15]");
    require(std::isfinite(dt_) && dt_ > 0.0, "UniformBSpline.knot_span", dt_, "must be finite and > 0");
    require(std::isfinite(t0_), "UniformBSpline.start_time", t0_, "must be finite");
    require(q_.cols() >= p_ + 1, "UniformBSpline.control_points", q_.cols(),
            "need at least degree + 1 control points");
    require(q_.allFinite(), "UniformBSpline.control_points", "non-finite", "must be finite");
  }

  void locate(double t, int& k, double& x) const {
    const double s = (t - t0_) / dt_;
    const int segs = num_segments();
    double fk = std::floor(s);
    if (!(fk >= 0.0)) fk = 0.0;  // also catches NaN
    k = static_cast<int>(std::min<double>(fk, segs - 1));
    x = std::clamp(s - k, 0.0, 1.0);
  }

  /// de Boor on the local control points of a segment; local knots u_i = i - p.
  static Vec3 de_boor(Eigen::Matrix<double, 3, kMaxDegree + 1>& d, int p, double x) {
    for (int r = 1; r <= p; ++r) {
      const double den = 1.0 / (p + 1 - r);
      for (int j = p; j >= r; --j) {
        const double alpha = (x - j + p) * den;
        d.col(j) = (1.0 - alpha) * d.col(j - 1) + alpha * d.col(j);
      }
    }
    return d.col(p);
  }

  ControlPoints q_;
  int p_ = 3;
  double dt_ = 1.0;
  double t0_ = 0.0;
};

}  // namespace vcore::spline
