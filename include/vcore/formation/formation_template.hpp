#pragma once
/// @file formation_template.hpp
/// The formation template (paper section II-A/B): the virtual core's start
/// and end (eq. 1-2), every drone's offset from the core in the initial
/// formation, xi_max and the clustering radius R of the core penalty.
///
/// Any number of drones N >= 1 and any 3-D shape: nothing is hard-coded.
///
/// Frame. The offsets are fixed in the *world* frame: the desired position
/// of drone i is p_i,des(t) = p_v(t) + offset_i (section II-C, "based on the
/// initial formation and the position of the virtual core"). The paper's
/// formation keeps its orientation when the core turns; it neither rotates
/// with the core's heading nor scales (the scale only enters the guide
/// points of eq. 11-14, module assign).
#include <optional>

#include "vcore/core/paper.hpp"
#include "vcore/core/error.hpp"
#include "vcore/core/types.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation {

struct FormationConfig {
  /// R = xi_max + margin [m] (section II-B; section IV-A uses 0.5 m, E5
  /// 1.0 m). Must be > 0: with R <= xi_max the outermost drone is penalised
  /// at its own start and "the planning falls into chaos".
  double margin = paper::kRadiusMargin;
  /// Explicit clustering radius R [m]; when set it replaces
  /// xi_max + margin and must be > xi_max.
  std::optional<double> radius;
};

class FormationTemplate {
 public:
  /// Template from the drones' start positions and goals (same order,
  /// drone id = index). The core starts at the centroid of the starts
  /// (eq. 1) and ends at the centroid of the goals (eq. 2); offset_i =
  /// p_i(t_s) - p_v(t_s); xi_max = max_i |offset_i|.
  /// @throws ConfigError naming the field: empty or mismatched lists,
  ///   non-finite positions, margin <= 0, radius <= xi_max.
  FormationTemplate(const Vec3List& starts, const Vec3List& goals, const FormationConfig& config = {});

  /// Template whose goals are the starts translated by `goal_offset` (the
  /// formation flies as a rigid block, as in every scenario of the paper).
  static FormationTemplate translated(const Vec3List& starts, const Vec3& goal_offset,
                                      const FormationConfig& config = {});

  int size() const noexcept { return static_cast<int>(offsets_.size()); }

  /// p_v(t_s), eq. 1 [m].
  const Vec3& core_start() const noexcept { return core_start_; }
  /// p_v(t_e), eq. 2 [m].
  const Vec3& core_goal() const noexcept { return core_goal_; }

  /// offset_i = p_i(t_s) - p_v(t_s) in the world frame [m]. Precondition 0 <= i < size().
  const Vec3& offset(DroneId i) const { return offsets_.at(static_cast<std::size_t>(i)); }
  const Vec3List& offsets() const noexcept { return offsets_; }

  /// The drones' own start positions and goals, as given.
  const Vec3List& starts() const noexcept { return starts_; }
  const Vec3List& goals() const noexcept { return goals_; }

  /// xi_max = max_i |p_i(t_s) - p_v(t_s)| [m] (section II-B).
  double xi_max() const noexcept { return xi_max_; }
  /// Clustering radius R of the core penalty (eq. 4) [m], > xi_max.
  double radius() const noexcept { return radius_; }

  /// p_i,des = p_v + offset_i [m].
  Vec3 desired_position(DroneId i, const Vec3& core_position) const { return core_position + offset(i); }
  /// p_i,des(t) = p_v(t) + offset_i on the core trajectory (t clamped to its domain) [m].
  Vec3 desired_position(DroneId i, const spline::UniformBSpline& core, double t) const {
    return core.position(t) + offset(i);
  }

 private:
  Vec3List starts_, goals_, offsets_;
  Vec3 core_start_ = Vec3::Zero(), core_goal_ = Vec3::Zero();
  double xi_max_ = 0.0, radius_ = 0.0;
};

/// Centroid of a non-empty list (eq. 1-2).
/// @throws ConfigError when `points` is empty.
Vec3 centroid(const Vec3List& points);

}  // namespace vcore::formation
