#include "vcore/sim/search_events.hpp"

#include <variant>

namespace vcore::sim {

void append_search_events(double t, double now, int drone, const Vec3& position, const agent::StepResult& r,
                          std::vector<TrialEvent>& out) {
  const comm::ActivationMsg* activation = nullptr;
  const comm::BoundaryResolvedMsg* resolved = nullptr;
  for (const comm::Message& m : r.outbox) {
    if (const auto* a = std::get_if<comm::ActivationMsg>(&m); a && a->initiator == drone && !activation)
      activation = a;
    if (const auto* b = std::get_if<comm::BoundaryResolvedMsg>(&m); b && b->resolution_time == now && !resolved)
      resolved = b;
  }
  if (r.large_obstacle_declared)
    out.push_back(TrialEvent{t, drone, -1, activation ? activation->collision_point : position, "large_obstacle"});
  if (resolved) out.push_back(TrialEvent{t, drone, -1, resolved->boundary_point, "boundary_point"});
  if (r.core_replanned)
    out.push_back(TrialEvent{t, drone, -1, resolved ? resolved->core_guide_point : position, "core_replanned"});
}

}  // namespace vcore::sim
