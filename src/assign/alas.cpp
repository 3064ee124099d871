#include "vcore/assign/alas.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>

#include "vcore/assign/hungarian.hpp"
#include "vcore/core/error.hpp"

namespace vcore::assign {

void AlasConfig::validate() const {
  require(std::isfinite(s_min) && s_min >= 0.0, "AlasConfig.s_min", s_min, "must be finite and >= 0");
  require(!std::isnan(s_max) && s_max > 0.0 && s_max >= s_min, "AlasConfig.s_max", s_max,
          "must be > 0 and >= s_min (may be +inf)");
  require(std::isfinite(min_separation) && min_separation >= 0.0, "AlasConfig.min_separation",
          min_separation, "must be finite and >= 0");
}

const char* to_string(AlasStatus s) noexcept {
  switch (s) {
    case AlasStatus::kOk: return "ok";
    case AlasStatus::kScaleClampedLow: return "scale_clamped_low";
    case AlasStatus::kScaleClampedHigh: return "scale_clamped_high";
    case AlasStatus::kScaleRangeEmpty: return "scale_range_empty";
    case AlasStatus::kDegenerateTemplate: return "degenerate_template";
    case AlasStatus::kEmpty: return "empty";
  }
  return "unknown";
}

std::ostream& operator<<(std::ostream& os, AlasStatus s) { return os << to_string(s); }

double min_pairwise_distance(const Vec3List& points) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < points.size(); ++a)
    for (std::size_t b = a + 1; b < points.size(); ++b) best = std::min(best, (points[a] - points[b]).norm());
  return best;
}

AlasResult alas(const Vec3List& positions, const Vec3List& template_points, const AlasConfig& config) {
  const auto t_start = std::chrono::steady_clock::now();
  config.validate();
  if (positions.size() != template_points.size())
    throw InvalidArgument("alas: positions (" + std::to_string(positions.size()) + ") and template_points (" +
                          std::to_string(template_points.size()) + ") must have the same size");
  for (const auto& p : positions)
    if (!p.allFinite()) throw InvalidArgument("alas: positions must be finite");
  for (const auto& p : template_points)
    if (!p.allFinite()) throw InvalidArgument("alas: template_points must be finite");

  AlasResult r;
  const int n = static_cast<int>(positions.size());
  if (n == 0) return r;  // kEmpty

  // Eq. 12: linear assignment on C_ij = -P_i . S_j. Centring both sets only
  // adds a per-row and a per-column constant, which no assignment sees; we
  // use the centred sets for numerical range (large world coordinates).
  Vec3 mean_p = Vec3::Zero(), mean_s = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    mean_p += positions[i];
    mean_s += template_points[i];
  }
  mean_p /= n;
  mean_s /= n;
  Eigen::MatrixXd cost(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) cost(i, j) = -(positions[i] - mean_p).dot(template_points[j] - mean_s);
  r.assignment = solve_assignment(cost);

  // Eq. 13 in closed form for that assignment.
  double num = 0.0, den = 0.0;
  for (int i = 0; i < n; ++i) {
    num += (positions[i] - mean_p).dot(template_points[r.assignment[i]] - mean_s);
    den += (template_points[i] - mean_s).squaredNorm();
  }
  const double d_min = min_pairwise_distance(template_points);
  double s_lo = config.s_min;
  if (config.min_separation > 0.0 && std::isfinite(d_min) && d_min > 0.0)
    s_lo = std::max(s_lo, config.min_separation / d_min);
  r.scale_lower = s_lo;

  const double scale_eps = 1e-12 * std::max(1.0, mean_s.squaredNorm());
  if (!(den > scale_eps)) {
    r.status = AlasStatus::kDegenerateTemplate;
    r.scale_unclamped = 1.0;
    r.scale = std::clamp(1.0, std::min(s_lo, config.s_max), config.s_max);
    if (s_lo > config.s_max) r.scale = s_lo;
  } else {
    const double s_star = num / den;
    r.scale_unclamped = s_star;
    if (s_lo > config.s_max) {
      r.status = AlasStatus::kScaleRangeEmpty;
      r.scale = s_lo;
    } else if (s_star < s_lo) {
      r.status = AlasStatus::kScaleClampedLow;
      r.scale = s_lo;
    } else if (s_star > config.s_max) {
      r.status = AlasStatus::kScaleClampedHigh;
      r.scale = config.s_max;
    } else {
      r.status = AlasStatus::kOk;
      r.scale = s_star;
    }
  }
  // d* for the scale used (eq. 13 with s fixed).
  r.translation = mean_p - r.scale * mean_s;
  r.guide_points.resize(static_cast<std::size_t>(n));
  r.cost = 0.0;
  for (int i = 0; i < n; ++i) {
    r.guide_points[i] = r.scale * template_points[r.assignment[i]] + r.translation;  // eq. 14
    r.cost += (positions[i] - r.guide_points[i]).squaredNorm();
  }
  r.compute_time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  return r;
}

}  // namespace vcore::assign
