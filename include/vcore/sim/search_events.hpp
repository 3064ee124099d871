#pragma once
/// @file search_events.hpp
/// The large-obstacle steps of one agent step as TrialEvents (for
/// series.json's `events` and the replay page's timeline,
/// docs/scenarios.md, "replay.html"), read from what Agent::step returned:
///
///   "large_obstacle"  the drone declared a large obstacle and initiated a
///                     boundary search (StepResult::large_obstacle_declared);
///                     at the collision point of its ActivationMsg (else
///                     at the drone);
///   "boundary_point"  the drone found the obstacle's end and broadcast a
///                     new BoundaryResolvedMsg (resolution_time == now; its
///                     re-sends are not events); at p_b;
///   "core_replanned"  the drone re-planned the virtual core
///                     (StepResult::core_replanned); at that step's g_c
///                     when it resolved a search, else at the drone.
///
/// ALAS guide points are not in a StepResult (each agent keeps its own).
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/sim/metrics.hpp"

namespace vcore::sim {

/// Append the events of one step of drone `drone` to `out`.
/// @param t        shared time of the step [s] (the events' time)
/// @param now      the time the agent was stepped at (its own clock) [s]
/// @param position the drone's position at the step [m]
void append_search_events(double t, double now, int drone, const Vec3& position, const agent::StepResult& r,
                          std::vector<TrialEvent>& out);

}  // namespace vcore::sim
