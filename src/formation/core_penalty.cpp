#include "vcore/formation/core_penalty.hpp"

#include <algorithm>
#include <cmath>

namespace vcore::formation {

CorePenalty::CorePenalty(const CorePenaltyConfig& config, const spline::UniformBSpline* core)
    : config_(config), core_(core) {
  set_radius(config.radius);
}

void CorePenalty::set_radius(double r) {
  require(std::isfinite(r) && r > 0.0, "CorePenaltyConfig.radius", r, "must be finite and > 0");
  config_.radius = r;
}

void CorePenalty::update_positions(const opt::SplineView& s) const {
  const int n = static_cast<int>(s.q.cols());
  const int first = std::max(0, s.first_free);
  const bool same = for_core_ == core_ && for_n_ == n && for_first_ == first && for_degree_ == s.degree &&
                    for_t0_ == s.start_time && for_dt_ == s.knot_span && for_core_degree_ == core_->degree() &&
                    for_core_t0_ == core_->start_time() && for_core_dt_ == core_->knot_span() &&
                    for_core_q_.cols() == core_->control_points().cols() &&
                    for_core_q_ == core_->control_points();
  if (same) return;
  const double half_p = 0.5 * (s.degree - 1);
  if (at_.size() < static_cast<std::size_t>(n)) at_.resize(static_cast<std::size_t>(n));
  for (int j = first; j < n; ++j)
    at_[static_cast<std::size_t>(j)] = core_->position(s.start_time + (j - half_p) * s.knot_span);  // control_point_time(j)
  for_core_ = core_;
  for_core_q_ = core_->control_points();
  for_core_degree_ = core_->degree();
  for_core_t0_ = core_->start_time();
  for_core_dt_ = core_->knot_span();
  for_n_ = n;
  for_first_ = first;
  for_degree_ = s.degree;
  for_t0_ = s.start_time;
  for_dt_ = s.knot_span;
}

double CorePenalty::evaluate(const opt::SplineView& s, ControlPoints& gradient) const {
  if (core_ == nullptr || core_->empty()) return 0.0;
  update_positions(s);
  const int n = static_cast<int>(s.q.cols());
  const double R = config_.radius;
  const double w = config_.scale_by_knot_span ? s.knot_span : 1.0;
  double cost = 0.0;
  for (int j = std::max(0, s.first_free); j < n; ++j) {
    const Vec3 diff = s.q.col(j) - at_[static_cast<std::size_t>(j)];
    const double d = diff.norm();
    if (!(d > R)) continue;  // inside the clustering area (also skips NaN)
    const double e = d - R;
    cost += w * e * e;
    gradient.col(j) += (2.0 * w * e / d) * diff;
  }
  return cost;
}

}  // namespace vcore::formation
