#pragma once
/// @file types.hpp
/// Geometry value types shared by every module. Units: metres, seconds.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

namespace vcore {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
using Mat3 = Eigen::Matrix3d;
/// Control points, one per column (3 x n).
using ControlPoints = Eigen::Matrix3Xd;
using Box3 = Eigen::AlignedBox3d;
using Vec3List = std::vector<Vec3, Eigen::aligned_allocator<Vec3>>;

/// Identifier of one drone in a swarm (0-based, dense).
using DroneId = int;

/// Kinematic state of a drone at one instant.
struct State {
  Vec3 position = Vec3::Zero();      ///< m
  Vec3 velocity = Vec3::Zero();      ///< m/s
  Vec3 acceleration = Vec3::Zero();  ///< m/s^2
};

inline bool all_finite(const Vec3& v) { return v.allFinite(); }
inline bool all_finite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite();
}

}  // namespace vcore
