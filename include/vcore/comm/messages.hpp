#pragma once
/// @file messages.hpp
/// Message value types exchanged between drones. Plain values: the
/// transport (in-process bus, Cyclone DDS, an integrator's radio) moves them,
/// the agent validates and applies them. No field has a hidden cap: sizes
/// are checked against the receiver's ValidationLimits.
#include <cstdint>
#include <string>
#include <variant>

#include "vcore/core/types.hpp"

namespace vcore::comm {

/// Receiver id meaning "every drone".
inline constexpr DroneId kBroadcast = -1;

/// A B-spline on the shared clock, as sent over the wire.
struct SplineData {
  int degree = 3;
  double knot_span = 0.0;    ///< dt [s]
  double start_time = 0.0;   ///< t_0 [s], shared clock
  ControlPoints control_points;  ///< 3 x N
};

/// A drone's current trajectory (EGO-Swarm broadcast), sent on every replan
/// and re-sent unchanged while no replan happens (docs/integration.md,
/// "Delivery"). Before its first plan a drone sends a hold trajectory (at
/// rest where it stands).
struct TrajectoryMsg {
  DroneId sender = 0;
  /// Increases with every new trajectory of `sender`; a re-send repeats it.
  /// Receivers refuse a sequence older than the one they hold.
  std::uint32_t sequence = 0;
  SplineData spline;
  /// Shared-clock time of sending [s]; receivers judge the trajectory's age
  /// by it. 0 = not stamped (read as spline.start_time).
  double stamp = 0.0;
  /// The core (version, issuer) this trajectory was planned on; issuer -1:
  /// none (baselines, or a drone still waiting for its core). A receiver
  /// holding a newer core sends it to this drone.
  std::uint32_t core_version = 0;
  DroneId core_issuer = -1;
};

/// The virtual-core trajectory (section II-A); replaces the core everywhere.
/// Ordered by (version, issuer): a late or duplicated message with an older
/// version is refused, never applied. The issuer re-sends its latest
/// version periodically; any drone holding it may relay it, addressed, to a
/// drone found on an older core (docs/integration.md, "Delivery").
struct CoreTrajectoryMsg {
  DroneId sender = 0;
  std::uint32_t version = 0;
  SplineData spline;
  /// The drone that planned this version (-1: the sender itself).
  DroneId issuer = -1;
  /// kBroadcast, or the one drone this relay is for.
  DroneId receiver = kBroadcast;
  double stamp = 0.0;  ///< shared-clock time of sending [s] (0 = not stamped)
};

/// The issuer of a core message (its sender when `issuer` is -1).
inline DroneId issuer_of(const CoreTrajectoryMsg& m) noexcept { return m.issuer < 0 ? m.sender : m.issuer; }

/// Boundary-search activation (section III-B), sent to the nearest drone
/// along a principal direction (or forwarded).
struct ActivationMsg {
  DroneId sender = 0;
  DroneId receiver = kBroadcast;
  DroneId initiator = 0;         ///< drone that started this search
  double initiation_time = 0.0;  ///< shared clock [s]; earliest wins conflicts
  Vec3 collision_point = Vec3::Zero();  ///< where the core trajectory hit
  Vec3 endpoint1 = Vec3::Zero();        ///< p_e1 along the principal direction
  Vec3 endpoint2 = Vec3::Zero();        ///< p_e2
  Vec3 search_direction = Vec3::Zero(); ///< unit direction the receiver should search along
  std::uint32_t hops = 0;               ///< forwarding count
};

/// The resolved drone's broadcast: boundary point p_b and the core version
/// re-planned through g_c (the core itself follows as CoreTrajectoryMsg).
struct BoundaryResolvedMsg {
  DroneId sender = 0;
  DroneId initiator = 0;
  double initiation_time = 0.0;
  Vec3 collision_point = Vec3::Zero();
  Vec3 boundary_point = Vec3::Zero();  ///< p_b
  Vec3 core_guide_point = Vec3::Zero(); ///< g_c
  std::uint32_t core_version = 0;      ///< version of the new core trajectory
  /// Shared-clock time of this broadcast [s] (>= initiation_time; 0 = not
  /// set, read as initiation_time). The search FSM uses it to tell a
  /// competing search (initiated before this resolution) from a successor.
  double resolution_time = 0.0;
};

/// A drone's own state, for monitors and ground stations.
struct StateMsg {
  DroneId sender = 0;
  double time = 0.0;  ///< shared clock [s]
  State state;
  std::uint8_t status = 0;  ///< agent status code (vcore::agent::AgentStatus)
};

using Message = std::variant<TrajectoryMsg, CoreTrajectoryMsg, ActivationMsg, BoundaryResolvedMsg, StateMsg>;

/// Sender of any message.
DroneId sender_of(const Message& m) noexcept;
/// Receiver of any message (kBroadcast unless addressed).
DroneId receiver_of(const Message& m) noexcept;
/// Stable kind name ("trajectory", "core", "activation", "resolved", "state").
const char* kind_of(const Message& m) noexcept;

}  // namespace vcore::comm
