#pragma once
/// @file validate.hpp
/// Validation of received messages (bad input on the wire).
/// Whatever arrives from a transport is checked here before the agent
/// applies it: a message with non-finite values, impossible sizes or an
/// unknown sender is refused and counted, never applied.
///
/// validate() is the hot path: noexcept, allocation-free. Only
/// check_limits() (configuration time) throws.
#include <array>
#include <cstddef>
#include <cstdint>
#include <ostream>

#include "vcore/comm/messages.hpp"

namespace vcore::comm {

/// Receiver-side bounds a message must satisfy. Every bound is inclusive.
struct ValidationLimits {
  /// Swarm size N; valid drone ids are 0 .. N-1. Must be >= 1.
  int num_drones = 1;
  /// Largest accepted number of control points of one spline.
  int max_control_points = 1000;
  /// Largest accepted B-spline degree (the paper flies degree 3).
  int max_degree = 7;
  /// Largest accepted |coordinate| of any point or control point [m].
  double max_abs_coordinate = 1e5;
  /// Largest accepted knot span dt [s]; dt must also be > 0.
  double max_knot_span = 10.0;
  /// Largest accepted |time| on the shared clock [s] (start times,
  /// initiation times, state stamps). 1e10 s admits Unix-epoch clocks.
  double max_abs_time = 1e10;
  /// Largest accepted |velocity| component in a StateMsg [m/s].
  double max_abs_velocity = 1e3;
  /// Largest accepted |acceleration| component in a StateMsg [m/s^2].
  double max_abs_acceleration = 1e4;
  /// Tolerance on | |search_direction| - 1 | of an ActivationMsg.
  double unit_tolerance = 1e-3;
  /// Largest accepted forwarding count of an ActivationMsg; 0 means
  /// num_drones (a forwarding chain never visits more drones than exist).
  int max_hops = 0;
};

/// Throws vcore::ConfigError naming the field when `limits` is unusable
/// (num_drones < 1, max_degree < 1, max_control_points < 2, non-positive
/// or non-finite bounds, max_hops < 0).
void check_limits(const ValidationLimits& limits);

/// Why a message was refused. kNone means accepted.
enum class Rejection : std::uint8_t {
  kNone = 0,
  kUnknownSender,   ///< sender outside 0 .. num_drones-1
  kBadReceiver,     ///< receiver neither kBroadcast nor a known drone other than sender
  kBadInitiator,    ///< initiator (or a core's issuer) outside 0 .. num_drones-1 (issuer: -1 also allowed)
  kNonFinite,       ///< a NaN or infinite value anywhere
  kBadDegree,       ///< degree < 1 or > max_degree
  kBadSize,         ///< fewer than degree+1 or more than max_control_points control points, or a malformed buffer
  kBadKnotSpan,     ///< knot span <= 0 or > max_knot_span
  kOutOfRange,      ///< a coordinate, time, velocity or acceleration beyond its bound
  kBadDirection,    ///< search direction not a unit vector
  kBadHops,         ///< forwarding count above the bound
  /// Well-formed, but older than what the receiver holds (a trajectory
  /// sequence or core version it has already superseded). Never returned by
  /// validate(): the receiver, which knows what it holds, records it.
  kStale,
};
/// Number of Rejection values (for tables indexed by reason).
inline constexpr std::size_t kNumRejections = 12;

/// Stable lower-case name ("none", "unknown_sender", "non_finite", ...).
const char* to_string(Rejection r) noexcept;
std::ostream& operator<<(std::ostream& os, Rejection r);

/// Kind of a message; the numeric value equals Message::index().
enum class MessageKind : std::uint8_t { kTrajectory = 0, kCore, kActivation, kResolved, kState };
/// Number of message kinds (= std::variant_size_v<Message>).
inline constexpr std::size_t kNumMessageKinds = 5;
/// Same names as kind_of(): "trajectory", "core", "activation", "resolved", "state".
const char* to_string(MessageKind k) noexcept;
std::ostream& operator<<(std::ostream& os, MessageKind k);
/// The kind of `m`.
MessageKind message_kind(const Message& m) noexcept;

/// Check one spline against the limits (degree, size, knot span, finite,
/// coordinate range, start time). Used by validate() for trajectory and core.
Rejection validate(const SplineData& spline, const ValidationLimits& limits) noexcept;

/// Check a received message. Returns the first failed rule, in the order of
/// the Rejection enum (sender first), or kNone. Never throws, never
/// allocates. `limits` is assumed to have passed check_limits().
Rejection validate(const Message& msg, const ValidationLimits& limits) noexcept;

/// Counters of accepted and refused messages by kind and reason. A plain
/// value (no allocation); the agent and each transport keep one.
class MessageStats {
 public:
  /// Count one message of `kind` with outcome `r` (kNone = accepted).
  void record(MessageKind kind, Rejection r) noexcept;
  /// Count `m` with outcome `r`.
  void record(const Message& m, Rejection r) noexcept { record(message_kind(m), r); }
  /// validate(m, limits), count the outcome, return it.
  Rejection check(const Message& m, const ValidationLimits& limits) noexcept;

  std::uint64_t accepted(MessageKind kind) const noexcept;
  std::uint64_t refused(MessageKind kind) const noexcept;
  std::uint64_t refused(MessageKind kind, Rejection r) const noexcept;
  /// Refused messages of every kind with reason `r`.
  std::uint64_t refused(Rejection r) const noexcept;
  std::uint64_t total_accepted() const noexcept;
  std::uint64_t total_refused() const noexcept;
  /// Add the counts of `other` to this.
  void merge(const MessageStats& other) noexcept;
  void reset() noexcept { *this = MessageStats{}; }

 private:
  // counts_[kind][reason]; reason 0 (kNone) counts accepted messages.
  std::array<std::array<std::uint64_t, kNumRejections>, kNumMessageKinds> counts_{};
};

/// One line per non-zero counter, e.g. "trajectory accepted 12, refused non_finite 1".
std::ostream& operator<<(std::ostream& os, const MessageStats& s);

}  // namespace vcore::comm
