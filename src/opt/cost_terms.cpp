#include "vcore/opt/cost_terms.hpp"

#include <cmath>

namespace vcore::opt {

namespace {
inline bool positive_limit(double v) { return !std::isnan(v) && v > 0.0; }
}  // namespace

// ---------------------------------------------------------------------------
// J_s
// ---------------------------------------------------------------------------
SmoothnessCost::SmoothnessCost(int order) : order_(order) {
  require(order >= 1 && order <= 6, "SmoothnessCost.order", order, "must be in [1, 6]");
  // Forward difference stencil: Delta^r Q_i = sum_j (-1)^(r-j) C(r, j) Q_{i+j}.
  double binom = 1.0;
  for (int j = 0; j <= order; ++j) {
    stencil_[j] = ((order - j) % 2 ? -binom : binom);
    binom = binom * (order - j) / (j + 1);
  }
}

double SmoothnessCost::evaluate(const SplineView& s, ControlPoints& g) const {
  const int n = static_cast<int>(s.q.cols());
  const int r = order_;
  double cost = 0.0;
  for (int i = 0; i + r < n; ++i) {
    Vec3 d = Vec3::Zero();
    for (int j = 0; j <= r; ++j) d += stencil_[j] * s.q.col(i + j);
    cost += d.squaredNorm();
    const Vec3 d2 = 2.0 * d;
    for (int j = 0; j <= r; ++j) g.col(i + j) += stencil_[j] * d2;
  }
  return cost;
}

// ---------------------------------------------------------------------------
// J_d
// ---------------------------------------------------------------------------
void FeasibilityLimits::validate() const {
  require(positive_limit(max_vel), "FeasibilityLimits.max_vel", max_vel, "must be > 0");
  require(positive_limit(max_acc), "FeasibilityLimits.max_acc", max_acc, "must be > 0");
  require(positive_limit(max_jerk), "FeasibilityLimits.max_jerk", max_jerk, "must be > 0 (inf = off)");
}

FeasibilityCost::FeasibilityCost(const FeasibilityLimits& limits) { set_limits(limits); }

void FeasibilityCost::set_limits(const FeasibilityLimits& limits) {
  limits.validate();
  limits_ = limits;
}

double FeasibilityCost::evaluate(const SplineView& s, ControlPoints& g) const {
  const int n = static_cast<int>(s.q.cols());
  const double dt = s.knot_span, idt = 1.0 / dt;
  double cost = 0.0;
  // Velocity control points V_i = (Q_{i+1} - Q_i)/dt, penalty scaled by dt^-2.
  if (s.degree >= 1 && std::isfinite(limits_.max_vel)) {
    const double vm = limits_.max_vel, scale = idt * idt;
    for (int i = 0; i + 1 < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double v = (s.q(k, i + 1) - s.q(k, i)) * idt;
        const double e = std::abs(v) - vm;
        if (e > 0.0) {
          cost += scale * e * e;
          const double dv = scale * 2.0 * e * (v > 0 ? 1.0 : -1.0) * idt;
          g(k, i + 1) += dv;
          g(k, i) -= dv;
        }
      }
    }
  }
  // Acceleration control points A_i = (Q_{i+2} - 2 Q_{i+1} + Q_i)/dt^2, unscaled.
  if (s.degree >= 2 && std::isfinite(limits_.max_acc)) {
    const double am = limits_.max_acc, idt2 = idt * idt;
    for (int i = 0; i + 2 < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double a = (s.q(k, i + 2) - 2.0 * s.q(k, i + 1) + s.q(k, i)) * idt2;
        const double e = std::abs(a) - am;
        if (e > 0.0) {
          cost += e * e;
          const double da = 2.0 * e * (a > 0 ? 1.0 : -1.0) * idt2;
          g(k, i + 2) += da;
          g(k, i + 1) -= 2.0 * da;
          g(k, i) += da;
        }
      }
    }
  }
  // Jerk control points J_i = (Q_{i+3} - 3 Q_{i+2} + 3 Q_{i+1} - Q_i)/dt^3, scaled by dt^2.
  if (s.degree >= 3 && std::isfinite(limits_.max_jerk)) {
    const double jm = limits_.max_jerk, idt3 = idt * idt * idt, scale = dt * dt;
    for (int i = 0; i + 3 < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double j = (s.q(k, i + 3) - 3.0 * s.q(k, i + 2) + 3.0 * s.q(k, i + 1) - s.q(k, i)) * idt3;
        const double e = std::abs(j) - jm;
        if (e > 0.0) {
          cost += scale * e * e;
          const double dj = scale * 2.0 * e * (j > 0 ? 1.0 : -1.0) * idt3;
          g(k, i + 3) += dj;
          g(k, i + 2) -= 3.0 * dj;
          g(k, i + 1) += 3.0 * dj;
          g(k, i) -= dj;
        }
      }
    }
  }
  return cost;
}

// ---------------------------------------------------------------------------
// J_c
// ---------------------------------------------------------------------------
ObstacleCost::ObstacleCost(double clearance) : clearance_(0.5) { set_clearance(clearance); }

void ObstacleCost::set_clearance(double clearance) {
  require(positive_limit(clearance) && std::isfinite(clearance), "ObstacleCost.clearance", clearance,
          "must be finite and > 0");
  clearance_ = clearance;
}

void ObstacleCost::reset(int n) {
  if (n < 0) n = 0;
  if (static_cast<int>(anchors_.size()) < n) anchors_.resize(static_cast<std::size_t>(n));
  for (auto& a : anchors_) a.clear();
  // Keep the vector's size at its maximum to retain inner capacities; the
  // logical size is `used_`.
  used_ = n;
}

void ObstacleCost::add_anchor(int i, const Anchor& a) {
  if (i < 0) return;
  if (i >= static_cast<int>(anchors_.size())) anchors_.resize(static_cast<std::size_t>(i) + 1);
  if (i >= used_) used_ = i + 1;
  anchors_[static_cast<std::size_t>(i)].push_back(a);
}

void ObstacleCost::clear_anchors(int i) {
  if (i >= 0 && i < static_cast<int>(anchors_.size())) anchors_[static_cast<std::size_t>(i)].clear();
}

int ObstacleCost::total_anchors() const noexcept {
  int t = 0;
  for (int i = 0; i < used_; ++i) t += static_cast<int>(anchors_[static_cast<std::size_t>(i)].size());
  return t;
}

double ObstacleCost::penalty(double d, double sf, double* deriv) noexcept {
  const double c = sf - d;
  if (c <= 0.0) {
    if (deriv) *deriv = 0.0;
    return 0.0;
  }
  if (c <= sf) {
    if (deriv) *deriv = -3.0 * c * c;  // d/dd of c^3
    return c * c * c;
  }
  if (deriv) *deriv = -(6.0 * sf * c - 3.0 * sf * sf);
  return 3.0 * sf * c * c - 3.0 * sf * sf * c + sf * sf * sf;
}

double ObstacleCost::evaluate(const SplineView& s, ControlPoints& g) const {
  const int n = std::min<int>(static_cast<int>(s.q.cols()), used_);
  double cost = 0.0;
  for (int i = 0; i < n; ++i) {
    for (const Anchor& a : anchors_[static_cast<std::size_t>(i)]) {
      const double d = (s.q.col(i) - a.p).dot(a.v);
      double dd;
      const double c = penalty(d, clearance_, &dd);
      if (c > 0.0) {
        cost += c;
        g.col(i) += dd * a.v;
      }
    }
  }
  return cost;
}

// ---------------------------------------------------------------------------
// J_w
// ---------------------------------------------------------------------------
void ReciprocalCost::Config::validate() const {
  require(positive_limit(clearance) && std::isfinite(clearance), "ReciprocalCost.clearance", clearance,
          "must be finite and > 0");
  require(positive_limit(z_scale) && std::isfinite(z_scale), "ReciprocalCost.z_scale", z_scale,
          "must be finite and > 0");
  require(check_fraction > 0.0 && check_fraction <= 1.0, "ReciprocalCost.check_fraction", check_fraction,
          "must be in (0, 1]");
}

ReciprocalCost::ReciprocalCost(const Config& config) { set_config(config); }

void ReciprocalCost::set_config(const Config& c) {
  c.validate();
  config_ = c;
}

void ReciprocalCost::set_neighbours(const std::vector<Neighbour>* neighbours) {
  neighbours_ = neighbours;
  cache_owner_ = nullptr;  // invalidate: the trajectories may have changed
}

double ReciprocalCost::evaluate(const SplineView& s, ControlPoints& g) const {
  if (!neighbours_ || neighbours_->empty()) return 0.0;
  const int n = static_cast<int>(s.q.cols());
  const int last = std::min(n, static_cast<int>(std::ceil(config_.check_fraction * n)));
  const int m = static_cast<int>(neighbours_->size());
  // Refresh the cache of neighbour positions at the control-point times.
  if (cache_owner_ != neighbours_ || cache_n_ != n || cache_p_ != s.degree || cache_dt_ != s.knot_span ||
      !(cache_t0_ == s.start_time)) {
    if (cache_.cols() < static_cast<Eigen::Index>(n) * m) cache_.resize(3, static_cast<Eigen::Index>(n) * m);
    for (int i = 0; i < last; ++i) {
      const double t = s.start_time + (i - 0.5 * (s.degree - 1)) * s.knot_span;
      for (int k = 0; k < m; ++k) {
        const auto& tr = (*neighbours_)[static_cast<std::size_t>(k)].trajectory;
        cache_.col(static_cast<Eigen::Index>(i) * m + k) =
            tr.empty() ? Vec3::Constant(std::numeric_limits<double>::infinity()) : tr.position(t);
      }
    }
    const Vec3 scale(1.0, 1.0, 1.0 / config_.z_scale);
    box_lo_.assign(static_cast<std::size_t>(m), Vec3::Constant(std::numeric_limits<double>::infinity()));
    box_hi_.assign(static_cast<std::size_t>(m), Vec3::Constant(-std::numeric_limits<double>::infinity()));
    for (int i = 0; i < last; ++i)
      for (int k = 0; k < m; ++k) {
        const Vec3 o = cache_.col(static_cast<Eigen::Index>(i) * m + k);
        if (!o.allFinite()) continue;
        box_lo_[static_cast<std::size_t>(k)] = box_lo_[static_cast<std::size_t>(k)].cwiseMin(o.cwiseProduct(scale));
        box_hi_[static_cast<std::size_t>(k)] = box_hi_[static_cast<std::size_t>(k)].cwiseMax(o.cwiseProduct(scale));
      }
    cache_owner_ = neighbours_;
    cache_n_ = n;
    cache_p_ = s.degree;
    cache_dt_ = s.knot_span;
    cache_t0_ = s.start_time;
  }
  const double iz2 = 1.0 / (config_.z_scale * config_.z_scale);
  double cost = 0.0;
  if (s.first_free >= last) return cost;
  // The neighbours within reach of the free control points' box (scaled
  // as the distance is); the others' terms are all zero.
  {
    const Vec3 scale(1.0, 1.0, 1.0 / config_.z_scale);
    Vec3 lo = s.q.col(s.first_free).cwiseProduct(scale), hi = lo;
    for (int i = s.first_free + 1; i < last; ++i) {
      lo = lo.cwiseMin(s.q.col(i).cwiseProduct(scale));
      hi = hi.cwiseMax(s.q.col(i).cwiseProduct(scale));
    }
    active_.clear();
    for (int k = 0; k < m; ++k) {
      const std::size_t uk = static_cast<std::size_t>(k);
      if (!(box_lo_[uk].x() <= box_hi_[uk].x())) continue;  // no finite position
      const double C = config_.clearance + (*neighbours_)[uk].margin + 1e-9;
      const Vec3 gap = (box_lo_[uk] - hi).cwiseMax(lo - box_hi_[uk]).cwiseMax(0.0);
      if (gap.squaredNorm() < C * C) active_.push_back(k);
    }
  }
  for (int i = s.first_free; i < last; ++i) {
    for (const int k : active_) {
      const double C = config_.clearance + (*neighbours_)[static_cast<std::size_t>(k)].margin;
      const Vec3 other = cache_.col(static_cast<Eigen::Index>(i) * m + k);
      if (!other.allFinite()) continue;
      const Vec3 diff = s.q.col(i) - other;
      const double d2 = diff.x() * diff.x() + diff.y() * diff.y() + diff.z() * diff.z() * iz2;
      if (d2 >= C * C) continue;
      const double d = std::sqrt(d2);
      const double e = C - d;
      cost += e * e;
      if (d > 1e-12) {
        const Vec3 dd(diff.x() / d, diff.y() / d, diff.z() * iz2 / d);
        g.col(i) += -2.0 * e * dd;
      }
    }
  }
  return cost;
}

// ---------------------------------------------------------------------------
// Floor and ceiling
// ---------------------------------------------------------------------------
void AltitudeCost::Limits::validate() const {
  require(!std::isnan(z_min) && z_min != std::numeric_limits<double>::infinity(), "AltitudeCost.z_min", z_min,
          "must be a number below +inf (-inf = no floor)");
  require(!std::isnan(z_max) && z_max != -std::numeric_limits<double>::infinity(), "AltitudeCost.z_max", z_max,
          "must be a number above -inf (+inf = no ceiling)");
  require(z_max > z_min, "AltitudeCost.z_max", z_max, "must be above z_min");
  require(std::isfinite(margin) && margin >= 0.0, "AltitudeCost.margin", margin, "must be finite and >= 0");
}

void AltitudeCost::set_limits(const Limits& l) {
  l.validate();
  limits_ = l;
}

double AltitudeCost::evaluate(const SplineView& s, ControlPoints& g) const {
  const int n = static_cast<int>(s.q.cols());
  // A band narrower than twice the margin: the penalty meets in the middle.
  const double mid = std::isfinite(limits_.z_min) && std::isfinite(limits_.z_max)
                         ? 0.5 * (limits_.z_min + limits_.z_max)
                         : std::numeric_limits<double>::quiet_NaN();
  double lo = limits_.z_min + limits_.margin, hi = limits_.z_max - limits_.margin;
  if (lo > hi) lo = hi = mid;
  double cost = 0.0;
  for (int i = s.first_free; i < n; ++i) {
    const double z = s.q(2, i);
    if (z < lo) {
      const double e = lo - z;
      cost += e * e;
      g(2, i) -= 2.0 * e;
    } else if (z > hi) {
      const double e = z - hi;
      cost += e * e;
      g(2, i) += 2.0 * e;
    }
  }
  return cost;
}

// ---------------------------------------------------------------------------
// Terminal
// ---------------------------------------------------------------------------
void TerminalCost::set_target(const Target& t) {
  require(t.position.allFinite(), "TerminalCost.position", t.position.transpose(), "must be finite");
  require(t.velocity.allFinite(), "TerminalCost.velocity", t.velocity.transpose(), "must be finite");
  require(t.position_weight >= 0.0 && std::isfinite(t.position_weight), "TerminalCost.position_weight",
          t.position_weight, "must be finite and >= 0");
  require(t.velocity_weight >= 0.0 && std::isfinite(t.velocity_weight), "TerminalCost.velocity_weight",
          t.velocity_weight, "must be finite and >= 0");
  require(t.acceleration_weight >= 0.0 && std::isfinite(t.acceleration_weight),
          "TerminalCost.acceleration_weight", t.acceleration_weight, "must be finite and >= 0");
  target_ = t;
}

double TerminalCost::evaluate(const SplineView& s, ControlPoints& g) const {
  const int n = static_cast<int>(s.q.cols());
  const int p = s.degree;
  if (n < p + 1) return 0.0;
  const int first = n - p - 1;  // first control point of the last segment
  double w[spline::kMaxDegree + 1];
  double cost = 0.0;
  auto add = [&](int order, const Vec3& target, double weight) {
    if (weight <= 0.0 || order > p) return;
    spline::UniformBSpline::basis(p, 1.0, order, s.knot_span, w);
    Vec3 x = Vec3::Zero();
    for (int j = 0; j <= p; ++j) x += w[j] * s.q.col(first + j);
    const Vec3 e = x - target;
    cost += weight * e.squaredNorm();
    for (int j = 0; j <= p; ++j) g.col(first + j) += (2.0 * weight * w[j]) * e;
  };
  add(0, target_.position, target_.position_weight);
  add(1, target_.velocity, target_.velocity_weight);
  add(2, Vec3::Zero(), target_.acceleration_weight);
  return cost;
}

}  // namespace vcore::opt
