#pragma once
/// @file alas.hpp
/// ALignment and task ASSignment (ALAS), paper section III-C, eq. 11-14
/// (after Agarwal and Akella, ICRA 2018). Given the drones' positions P_i
/// and the formation template S_j = p_{j,des}(t_c) around the core guide
/// point g_c, find the permutation phi, scale s and translation d that
/// minimize sum_i |P_i - (s S_phi(i) + d)|^2 (eq. 12, 13):
///  - for any s > 0 the best phi is the linear assignment with cost
///    C_ij = -P_i . S_j (independent of s and d): Hungarian algorithm;
///  - for that phi, with centred P~ and S~:
///      s* = sum_i P~_i . S~_phi(i) / sum_j |S~_j|^2,
///      d* = mean(P) - s* mean(S);
///  - s is clamped to [s_lo, s_max] with s_lo = max(s_min, min_separation /
///    min_{j != k} |S_j - S_k|) (drones stay apart); d is re-optimized for the
///    clamped s (d = mean(P) - s mean(S)), which keeps phi optimal;
///  - guide points g_i = s S_phi(i) + d (eq. 14).
#include <iosfwd>
#include <limits>
#include <vector>

#include "vcore/core/types.hpp"

namespace vcore::assign {

struct AlasConfig {
  /// Lower bound of the scale s [-], >= 0. Default 0 (only the separation
  /// bound below applies).
  double s_min = 0.0;
  /// Upper bound of the scale s [-], >= s_min; set from the free space the
  /// boundary search found (e.g. half the gap width over the template
  /// radius). Default +inf (no bound).
  double s_max = std::numeric_limits<double>::infinity();
  /// Minimum distance between two guide points [m], >= 0: raises the lower
  /// bound of s to min_separation / (smallest pairwise template distance).
  /// Default 0 (off). EGO-Swarm's swarm clearance is 1.0 m.
  double min_separation = 0.0;
  /// Throws ConfigError naming the field.
  void validate() const;
};

enum class AlasStatus {
  kOk = 0,              ///< s* inside the allowed range
  kScaleClampedLow,     ///< s* below s_lo: s = s_lo
  kScaleClampedHigh,    ///< s* above s_max: s = s_max
  kScaleRangeEmpty,     ///< s_lo > s_max: the separation wins, s = s_lo
  kDegenerateTemplate,  ///< all template points coincide (or N = 1): s = clamp(1)
  kEmpty,               ///< no drones
};
const char* to_string(AlasStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, AlasStatus s);

struct AlasResult {
  AlasStatus status = AlasStatus::kEmpty;
  /// phi: drone i -> template index (a permutation of 0..N-1).
  std::vector<int> assignment;
  double scale = 1.0;            ///< s used for the guide points [-]
  double scale_unclamped = 1.0;  ///< s* of eq. 13 before clamping [-]
  double scale_lower = 0.0;      ///< s_lo actually applied [-]
  Vec3 translation = Vec3::Zero();  ///< d [m]
  Vec3List guide_points;         ///< g_i = s S_phi(i) + d, one per drone [m]
  /// sum_i |P_i - g_i|^2 at the returned s, d (the objective of eq. 12) [m^2].
  double cost = 0.0;
  double compute_time_ms = 0.0;  ///< wall time of the call [ms]
};

/// Solve ALAS (eq. 11-14). O(N^3); allocates its result and an N x N cost
/// matrix (it runs once per boundary resolution, not in the control loop).
/// @param positions current drone positions P_i(t_c), N entries, finite.
/// @param template_points S_j = p_{j,des}(t_c), N entries, finite.
/// @throws InvalidArgument when the sizes differ or an entry is not finite;
///         ConfigError for an invalid config.
AlasResult alas(const Vec3List& positions, const Vec3List& template_points, const AlasConfig& config);

/// Smallest distance between two distinct template points [m]; +inf for
/// fewer than two points.
double min_pairwise_distance(const Vec3List& points);

}  // namespace vcore::assign
