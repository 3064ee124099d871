/// @file conversions.cpp
#include "vcore/agent/conversions.hpp"

namespace vcore::agent {

comm::SplineData to_data(const spline::UniformBSpline& s) {
  return comm::SplineData{s.degree(), s.knot_span(), s.start_time(), s.control_points()};
}

spline::UniformBSpline from_data(const comm::SplineData& d) {
  return spline::UniformBSpline(d.control_points, d.degree, d.knot_span, d.start_time);
}

search::LargeObstacleReport to_report(const obstacle::DetectionResult& d) {
  search::LargeObstacleReport rep;
  rep.collision_point = d.collision_point;
  rep.endpoint1 = d.obstacle.endpoint1;
  rep.endpoint2 = d.obstacle.endpoint2;
  rep.principal_direction = d.obstacle.principal_direction;
  return rep;
}

search::LocalSearchResult to_local_result(const obstacle::BoundaryPointResult& b) {
  search::LocalSearchResult lr;
  lr.found = b.found;
  lr.boundary_point = b.boundary_point;
  lr.principal_direction = b.principal_direction;
  lr.endpoint = b.endpoint;
  lr.has_endpoint = b.obstacle_seen;
  return lr;
}

}  // namespace vcore::agent
