#include "vcore/comm/validate.hpp"

#include <cmath>

#include "vcore/core/error.hpp"

namespace vcore::comm {

void check_limits(const ValidationLimits& l) {
  require(l.num_drones >= 1, "ValidationLimits.num_drones", l.num_drones, ">= 1");
  require(l.max_degree >= 1, "ValidationLimits.max_degree", l.max_degree, ">= 1");
  require(l.max_control_points >= 2, "ValidationLimits.max_control_points", l.max_control_points, ">= 2");
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  require(positive(l.max_abs_coordinate), "ValidationLimits.max_abs_coordinate", l.max_abs_coordinate, "finite, > 0");
  require(positive(l.max_knot_span), "ValidationLimits.max_knot_span", l.max_knot_span, "finite, > 0");
  require(positive(l.max_abs_time), "ValidationLimits.max_abs_time", l.max_abs_time, "finite, > 0");
  require(positive(l.max_abs_velocity), "ValidationLimits.max_abs_velocity", l.max_abs_velocity, "finite, > 0");
  require(positive(l.max_abs_acceleration), "ValidationLimits.max_abs_acceleration", l.max_abs_acceleration,
          "finite, > 0");
  require(positive(l.unit_tolerance) && l.unit_tolerance < 1.0, "ValidationLimits.unit_tolerance",
          l.unit_tolerance, "in (0, 1)");
  require(l.max_hops >= 0, "ValidationLimits.max_hops", l.max_hops, ">= 0 (0 = num_drones)");
}

const char* to_string(Rejection r) noexcept {
  switch (r) {
    case Rejection::kNone: return "none";
    case Rejection::kUnknownSender: return "unknown_sender";
    case Rejection::kBadReceiver: return "bad_receiver";
    case Rejection::kBadInitiator: return "bad_initiator";
    case Rejection::kNonFinite: return "non_finite";
    case Rejection::kBadDegree: return "bad_degree";
    case Rejection::kBadSize: return "bad_size";
    case Rejection::kBadKnotSpan: return "bad_knot_span";
    case Rejection::kOutOfRange: return "out_of_range";
    case Rejection::kBadDirection: return "bad_direction";
    case Rejection::kBadHops: return "bad_hops";
    case Rejection::kStale: return "stale";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, Rejection r) { return os << to_string(r); }

const char* to_string(MessageKind k) noexcept {
  switch (k) {
    case MessageKind::kTrajectory: return "trajectory";
    case MessageKind::kCore: return "core";
    case MessageKind::kActivation: return "activation";
    case MessageKind::kResolved: return "resolved";
    case MessageKind::kState: return "state";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, MessageKind k) { return os << to_string(k); }

MessageKind message_kind(const Message& m) noexcept {
  static_assert(std::variant_size_v<Message> == kNumMessageKinds, "update MessageKind");
  return static_cast<MessageKind>(m.index());
}

namespace {

bool known(DroneId id, const ValidationLimits& l) { return id >= 0 && id < l.num_drones; }

bool finite(const Vec3& v) { return v.allFinite(); }

bool in_range(const Vec3& v, double bound) { return v.cwiseAbs().maxCoeff() <= bound; }

bool time_ok(double t, const ValidationLimits& l) { return std::fabs(t) <= l.max_abs_time; }

Rejection check_trajectory(const TrajectoryMsg& m, const ValidationLimits& l) {
  if (m.core_issuer != -1 && !known(m.core_issuer, l)) return Rejection::kBadInitiator;
  if (!std::isfinite(m.stamp)) return Rejection::kNonFinite;
  if (const Rejection r = validate(m.spline, l); r != Rejection::kNone) return r;
  if (!time_ok(m.stamp, l)) return Rejection::kOutOfRange;
  return Rejection::kNone;
}

Rejection check_core(const CoreTrajectoryMsg& m, const ValidationLimits& l) {
  if (m.receiver != kBroadcast && (!known(m.receiver, l) || m.receiver == m.sender)) return Rejection::kBadReceiver;
  if (m.issuer != -1 && !known(m.issuer, l)) return Rejection::kBadInitiator;
  if (!std::isfinite(m.stamp)) return Rejection::kNonFinite;
  if (const Rejection r = validate(m.spline, l); r != Rejection::kNone) return r;
  if (!time_ok(m.stamp, l)) return Rejection::kOutOfRange;
  return Rejection::kNone;
}

Rejection check_activation(const ActivationMsg& a, const ValidationLimits& l) {
  if (a.receiver != kBroadcast && (!known(a.receiver, l) || a.receiver == a.sender)) return Rejection::kBadReceiver;
  if (!known(a.initiator, l)) return Rejection::kBadInitiator;
  if (!std::isfinite(a.initiation_time) || !finite(a.collision_point) || !finite(a.endpoint1) ||
      !finite(a.endpoint2) || !finite(a.search_direction))
    return Rejection::kNonFinite;
  const double c = l.max_abs_coordinate;
  if (!time_ok(a.initiation_time, l) || !in_range(a.collision_point, c) || !in_range(a.endpoint1, c) ||
      !in_range(a.endpoint2, c))
    return Rejection::kOutOfRange;
  if (std::fabs(a.search_direction.norm() - 1.0) > l.unit_tolerance) return Rejection::kBadDirection;
  const std::uint32_t max_hops = static_cast<std::uint32_t>(l.max_hops > 0 ? l.max_hops : l.num_drones);
  if (a.hops > max_hops) return Rejection::kBadHops;
  return Rejection::kNone;
}

Rejection check_resolved(const BoundaryResolvedMsg& b, const ValidationLimits& l) {
  if (!known(b.initiator, l)) return Rejection::kBadInitiator;
  if (!std::isfinite(b.initiation_time) || !std::isfinite(b.resolution_time) || !finite(b.collision_point) ||
      !finite(b.boundary_point) || !finite(b.core_guide_point))
    return Rejection::kNonFinite;
  const double c = l.max_abs_coordinate;
  if (!time_ok(b.initiation_time, l) || !time_ok(b.resolution_time, l) || !in_range(b.collision_point, c) || !in_range(b.boundary_point, c) ||
      !in_range(b.core_guide_point, c))
    return Rejection::kOutOfRange;
  return Rejection::kNone;
}

Rejection check_state(const StateMsg& s, const ValidationLimits& l) {
  if (!std::isfinite(s.time) || !all_finite(s.state)) return Rejection::kNonFinite;
  if (!time_ok(s.time, l) || !in_range(s.state.position, l.max_abs_coordinate) ||
      !in_range(s.state.velocity, l.max_abs_velocity) || !in_range(s.state.acceleration, l.max_abs_acceleration))
    return Rejection::kOutOfRange;
  return Rejection::kNone;
}

}  // namespace

Rejection validate(const SplineData& s, const ValidationLimits& l) noexcept {
  if (!std::isfinite(s.knot_span) || !std::isfinite(s.start_time) || !s.control_points.allFinite())
    return Rejection::kNonFinite;
  if (s.degree < 1 || s.degree > l.max_degree) return Rejection::kBadDegree;
  const Eigen::Index n = s.control_points.cols();
  if (n < s.degree + 1 || n > l.max_control_points) return Rejection::kBadSize;
  if (!(s.knot_span > 0.0) || s.knot_span > l.max_knot_span) return Rejection::kBadKnotSpan;
  if (!time_ok(s.start_time, l) || s.control_points.cwiseAbs().maxCoeff() > l.max_abs_coordinate)
    return Rejection::kOutOfRange;
  return Rejection::kNone;
}

Rejection validate(const Message& msg, const ValidationLimits& l) noexcept {
  if (!known(sender_of(msg), l)) return Rejection::kUnknownSender;
  switch (message_kind(msg)) {
    case MessageKind::kTrajectory: return check_trajectory(std::get<TrajectoryMsg>(msg), l);
    case MessageKind::kCore: return check_core(std::get<CoreTrajectoryMsg>(msg), l);
    case MessageKind::kActivation: return check_activation(std::get<ActivationMsg>(msg), l);
    case MessageKind::kResolved: return check_resolved(std::get<BoundaryResolvedMsg>(msg), l);
    case MessageKind::kState: return check_state(std::get<StateMsg>(msg), l);
  }
  return Rejection::kNone;
}

// ---------------------------------------------------------------------------
// MessageStats
// ---------------------------------------------------------------------------

void MessageStats::record(MessageKind kind, Rejection r) noexcept {
  const auto k = static_cast<std::size_t>(kind);
  const auto i = static_cast<std::size_t>(r);
  if (k < kNumMessageKinds && i < kNumRejections) ++counts_[k][i];
}

Rejection MessageStats::check(const Message& m, const ValidationLimits& limits) noexcept {
  const Rejection r = validate(m, limits);
  record(m, r);
  return r;
}

std::uint64_t MessageStats::accepted(MessageKind kind) const noexcept {
  return counts_[static_cast<std::size_t>(kind)][0];
}

std::uint64_t MessageStats::refused(MessageKind kind) const noexcept {
  std::uint64_t n = 0;
  const auto& row = counts_[static_cast<std::size_t>(kind)];
  for (std::size_t i = 1; i < kNumRejections; ++i) n += row[i];
  return n;
}

std::uint64_t MessageStats::refused(MessageKind kind, Rejection r) const noexcept {
  if (r == Rejection::kNone) return 0;
  return counts_[static_cast<std::size_t>(kind)][static_cast<std::size_t>(r)];
}

std::uint64_t MessageStats::refused(Rejection r) const noexcept {
  if (r == Rejection::kNone) return 0;
  std::uint64_t n = 0;
  for (const auto& row : counts_) n += row[static_cast<std::size_t>(r)];
  return n;
}

std::uint64_t MessageStats::total_accepted() const noexcept {
  std::uint64_t n = 0;
  for (const auto& row : counts_) n += row[0];
  return n;
}

std::uint64_t MessageStats::total_refused() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t k = 0; k < kNumMessageKinds; ++k) n += refused(static_cast<MessageKind>(k));
  return n;
}

void MessageStats::merge(const MessageStats& other) noexcept {
  for (std::size_t k = 0; k < kNumMessageKinds; ++k)
    for (std::size_t i = 0; i < kNumRejections; ++i) counts_[k][i] += other.counts_[k][i];
}

std::ostream& operator<<(std::ostream& os, const MessageStats& s) {
  bool any = false;
  for (std::size_t k = 0; k < kNumMessageKinds; ++k) {
    const auto kind = static_cast<MessageKind>(k);
    const std::uint64_t acc = s.accepted(kind);
    const std::uint64_t ref = s.refused(kind);
    if (acc == 0 && ref == 0) continue;
    if (any) os << '\n';
    any = true;
    os << kind << " accepted " << acc;
    for (std::size_t i = 1; i < kNumRejections; ++i) {
      const auto r = static_cast<Rejection>(i);
      if (const std::uint64_t n = s.refused(kind, r)) os << ", refused " << r << ' ' << n;
    }
  }
  if (!any) os << "no messages";
  return os;
}

}  // namespace vcore::comm
