/// @file policy.cpp
#include "vcore/agent/policy.hpp"

#include <cmath>

#include "vcore/core/error.hpp"

namespace vcore::agent {

const std::vector<PolicyField>& policy_fields() {
  using P = AgentPolicy;
  static const std::vector<PolicyField> f = {
      {"detection_period", &P::detection_period, nullptr, 0.0, true, "s"},
      {"search_lifetime", &P::search_lifetime, nullptr, 0.0, true, "s"},
      {"local_search_timeout", &P::local_search_timeout, nullptr, 0.0, true, "s"},
      {"search_cooldown", &P::search_cooldown, nullptr, 0.0, false, "s"},
      {"unresolved_speed_factor", &P::unresolved_speed_factor, nullptr, 0.0, true, ""},
      {"guide_lifetime", &P::guide_lifetime, nullptr, 0.0, true, "s"},
      {"guide_pass_distance", &P::guide_pass_distance, nullptr, 0.0, false, "m"},
      {"alas_min_separation", &P::alas_min_separation, nullptr, 0.0, true, "m"},
      {"alas_scale_max", &P::alas_scale_max, nullptr, 0.0, true, ""},
      {"hand_over_distance", &P::hand_over_distance, nullptr, 0.0, true, "m"},
      {"retry_backoff", &P::retry_backoff, nullptr, 0.0, true, "s"},
      {"braking_step", &P::braking_step, nullptr, 0.0, true, "s"},
      {"allocation_hysteresis", &P::allocation_hysteresis, nullptr, 0.0, false, ""},
      {"core_term_drop_after", nullptr, &P::core_term_drop_after, 1.0, false, "plans"},
      {"escape_after", nullptr, &P::escape_after, 1.0, false, "plans"},
      {"progress_distance", &P::progress_distance, nullptr, 0.0, true, "m"},
      {"detour_check_period", &P::detour_check_period, nullptr, 0.0, true, "s"},
      {"detour_after_failures", nullptr, &P::detour_after_failures, 1.0, false, "plans"},
      {"detour_search_period", &P::detour_search_period, nullptr, 0.0, true, "s"},
      {"detour_clearance", &P::detour_clearance, nullptr, 0.0, false, "m"},
      {"trail_period", &P::trail_period, nullptr, 0.0, true, "s"},
      {"core_wait_stagger", &P::core_wait_stagger, nullptr, 0.0, false, "s"},
      {"lost_link_altitude_offset", &P::lost_link_altitude_offset, nullptr, 0.0, true, "m"},
      {"lost_link_age", &P::lost_link_age, nullptr, 0.0, true, "s"},
      {"lost_link_descent_radius", &P::lost_link_descent_radius, nullptr, 0.0, true, "m"},
      {"lost_link_climb_distance", &P::lost_link_climb_distance, nullptr, 0.0, true, "m"},
      {"quiet_path_spacing", &P::quiet_path_spacing, nullptr, 0.0, true, "m"},
  };
  return f;
}

std::string policy_value_error(const PolicyField& f, double v) {
  const std::string bound = std::string(f.min_open ? "> " : ">= ") + (f.min == 0.0 ? "0" : "1");
  if (!std::isfinite(v)) return "must be finite and " + bound;
  if (f.min_open ? !(v > f.min) : !(v >= f.min)) return "must be " + bound;
  if (f.count && v != std::floor(v)) return "must be a whole number " + bound;
  if (f.real == &AgentPolicy::unresolved_speed_factor && v > 1.0) return "must be <= 1 (a slow-down)";
  return {};
}

bool set_policy_field(AgentPolicy& p, const std::string& name, double v) {
  for (const PolicyField& f : policy_fields()) {
    if (name != f.name) continue;
    if (f.real) p.*(f.real) = v;
    else p.*(f.count) = static_cast<int>(v);
    return true;
  }
  return false;
}

void AgentPolicy::validate() const {
  for (const PolicyField& f : policy_fields()) {
    const double v = f.real ? this->*(f.real) : static_cast<double>(this->*(f.count));
    const std::string why = policy_value_error(f, v);
    if (!why.empty()) throw ConfigError(std::string("AgentPolicy.") + f.name, why + " (got " + std::to_string(v) + ")");
  }
  if (local_search_timeout > search_lifetime)
    throw ConfigError("AgentPolicy.local_search_timeout", "must be <= search_lifetime");
}

}  // namespace vcore::agent
