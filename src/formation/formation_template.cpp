#include "vcore/formation/formation_template.hpp"

#include <cmath>
#include <string>

namespace vcore::formation {

namespace {

void require_finite_list(const Vec3List& points, const char* name) {
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      throw ConfigError(std::string("FormationTemplate.") + name + "[" + std::to_string(i) + "]",
                        "must be finite");
}

}  // namespace

Vec3 centroid(const Vec3List& points) {
  require(!points.empty(), "formation::centroid.points", points.size(), "need at least one point");
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : points) c += p;
  return c / static_cast<double>(points.size());
}

FormationTemplate::FormationTemplate(const Vec3List& starts, const Vec3List& goals,
                                     const FormationConfig& config)
    : starts_(starts), goals_(goals) {
  require(!starts.empty(), "FormationTemplate.starts", starts.size(), "need at least one drone");
  require(goals.size() == starts.size(), "FormationTemplate.goals", goals.size(),
          "must have one goal per start");
  require_finite_list(starts, "starts");
  require_finite_list(goals, "goals");
  require(std::isfinite(config.margin) && config.margin > 0.0, "FormationConfig.margin", config.margin,
          "must be finite and > 0 (R must exceed xi_max, section II-B)");

  core_start_ = centroid(starts);  // eq. 1
  core_goal_ = centroid(goals);    // eq. 2
  offsets_.reserve(starts.size());
  xi_max_ = 0.0;
  for (const Vec3& p : starts) {
    offsets_.push_back(p - core_start_);
    xi_max_ = std::max(xi_max_, offsets_.back().norm());
  }
  if (config.radius) {
    const double r = *config.radius;
    if (!(std::isfinite(r) && r > xi_max_))
      throw ConfigError("FormationConfig.radius",
                        "invalid value " + detail::to_text(r) + " (must be finite and > xi_max = " +
                            detail::to_text(xi_max_) + "; section II-B: planning falls into chaos)");
    radius_ = r;
  } else {
    radius_ = xi_max_ + config.margin;
  }
}

FormationTemplate FormationTemplate::translated(const Vec3List& starts, const Vec3& goal_offset,
                                                const FormationConfig& config) {
  require(goal_offset.allFinite(), "FormationTemplate.goal_offset", goal_offset.transpose(), "must be finite");
  Vec3List goals = starts;
  for (Vec3& g : goals) g += goal_offset;
  return FormationTemplate(starts, goals, config);
}

}  // namespace vcore::formation
