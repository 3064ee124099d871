#include "vcore/formation/core_penalty.hpp"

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

double CorePenalty::evaluate(const opt::SplineView& s, ControlPoints& gradient) const {
  if (core_ == nullptr || core_->empty()) return 0.0;
  const int n = static_cast<int>(s.q.cols());
  const double R = config_.radius;
  const double w = config_.scale_by_knot_span ? s.knot_span : 1.0;
  const double half_p = 0.5 * (s.degree - 1);
  double cost = 0.0;
  for (int j = std::max(0, s.first_free); j < n; ++j) {
    const double t = s.start_time + (j - half_p) * s.knot_span;  // control_point_time(j)
    const Vec3 diff = s.q.col(j) - core_->position(t);
    const double d = diff.norm();
    if (!(d > R)) continue;  // inside the clustering area (also skips NaN)
    const double e = d - R;
    cost += w * e * e;
    gradient.col(j) += (2.0 * w * e / d) * diff;
  }
  return cost;
}

}  // namespace vcore::formation
