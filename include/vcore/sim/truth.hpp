#pragma once
/// @file truth.hpp
/// Collision truth on the executed path (the success conditions of
/// docs/scenarios.md, "What a trial measures"): the body sphere swept over each simulation step is a
/// capsule, checked with FCL against the true shapes, so a drone that passes
/// through a thin wall between two samples still collides. FCL stays behind
/// the pimpl; this header needs only Eigen.
#include <limits>
#include <memory>

#include "vcore/core/types.hpp"
#include "vcore/sim/world.hpp"

namespace vcore::sim {

/// Result of checking one step of one drone's executed path.
struct SegmentCheck {
  /// The body sphere (radius body_radius) swept from a to b touches or
  /// enters an obstacle (FCL capsule-vs-shape collision).
  bool collides = false;
  /// Clearance of the *body centre path*: distance from the segment a-b to
  /// the nearest obstacle surface [m], 0 when the centre path enters an
  /// obstacle. collides <=> min_clearance < body_radius (up to FCL tolerance).
  /// Exact when below TruthChecker's clearance_horizon; +infinity when no
  /// obstacle lies within that horizon.
  double min_clearance = std::numeric_limits<double>::infinity();
  /// Point of the centre path nearest to an obstacle (valid when min_clearance is finite).
  Vec3 closest_point = Vec3::Zero();
  /// FCL contact point when collides (else = closest_point).
  Vec3 contact_point = Vec3::Zero();
  /// Index of the nearest obstacle: cylinders first (World::cylinders()
  /// order), then boxes (cylinders().size() + box index); -1 when none is near.
  int obstacle = -1;
};

class TruthChecker {
 public:
  /// @param world          the true world (copied shapes; the World may go away)
  /// @param body_radius    drone body radius [m], > 0
  /// @param clearance_horizon  clearances above this are not computed exactly [m], > 0
  TruthChecker(const World& world, double body_radius, double clearance_horizon = 2.0);
  ~TruthChecker();
  TruthChecker(TruthChecker&&) noexcept;
  TruthChecker& operator=(TruthChecker&&) noexcept;
  TruthChecker(const TruthChecker&) = delete;
  TruthChecker& operator=(const TruthChecker&) = delete;

  /// Check the body swept from a to b (one simulation step). Never throws;
  /// does not allocate. Thread-safe (const).
  SegmentCheck check_segment(const Vec3& a, const Vec3& b) const;
  /// Check a single position (a == b).
  SegmentCheck check_point(const Vec3& p) const { return check_segment(p, p); }
  /// Both ends inside the world bounds (the bounds are a box, so the whole
  /// segment is then inside).
  bool segment_in_bounds(const Vec3& a, const Vec3& b) const;
  double body_radius() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Smallest distance between two segments p0-p1 and q0-q1 (any points of
/// each) [m]. A conservative bound for two drones moving over one step.
double segment_segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);

/// Smallest distance between two points moving linearly over the same time
/// interval: min over s in [0, 1] of |(a0 + s (a1 - a0)) - (b0 + s (b1 - b0))|
/// [m]. The exact continuous drone-to-drone distance over one step (both
/// drones move at once); >= segment_segment_distance.
double synchronous_distance(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1);

}  // namespace vcore::sim
