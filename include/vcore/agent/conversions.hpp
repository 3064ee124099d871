#pragma once
/// @file conversions.hpp
/// The conversions between the modules' result types the agent glues
/// together, in one place (the agent and the tests use these):
/// trajectories to and from their message form, the detector's results to
/// the boundary search's inputs.
#include "vcore/comm/messages.hpp"
#include "vcore/obstacle/detector.hpp"
#include "vcore/search/boundary_search.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::agent {

/// A trajectory as a message carries it (degree, knot span, start time, control points).
comm::SplineData to_data(const spline::UniformBSpline& s);
/// Back from a message (validate the message first: comm/validate.hpp).
spline::UniformBSpline from_data(const comm::SplineData& d);

/// Alg. 1's large obstacle as the boundary search's initiation report.
search::LargeObstacleReport to_report(const obstacle::DetectionResult& d);

/// The local step's result (LargeObstacleDetector::find_boundary_point) as
/// the boundary search's answer to kSearchLocal: found when the detector
/// found free neighbours (the agent may veto a gap its map blocks), the
/// endpoint only when the own map holds the obstacle.
search::LocalSearchResult to_local_result(const obstacle::BoundaryPointResult& b);

}  // namespace vcore::agent
