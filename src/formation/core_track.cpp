#include "vcore/formation/core_track.hpp"

#include <cmath>
#include <ostream>

namespace vcore::formation {

const char* to_string(CoreUpdateStatus s) noexcept {
  switch (s) {
    case CoreUpdateStatus::kApplied: return "applied";
    case CoreUpdateStatus::kStale: return "stale";
    case CoreUpdateStatus::kDuplicate: return "duplicate";
    case CoreUpdateStatus::kInvalid: return "invalid";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, CoreUpdateStatus s) { return os << to_string(s); }

CoreUpdateStatus CoreTrack::update(std::uint32_t version, DroneId issuer, const spline::UniformBSpline& core) {
  if (core.empty() || issuer < 0 || !core.control_points().allFinite()) {
    ++invalid_;
    return CoreUpdateStatus::kInvalid;
  }
  if (has_core_) {
    if (version == version_ && issuer == issuer_) {
      ++duplicate_;
      return CoreUpdateStatus::kDuplicate;
    }
    if (version < version_ || (version == version_ && issuer < issuer_)) {
      ++stale_;
      return CoreUpdateStatus::kStale;
    }
  }
  core_ = core;
  version_ = version;
  issuer_ = issuer;
  has_core_ = true;
  ++applied_;
  return CoreUpdateStatus::kApplied;
}

CoreUpdateStatus CoreTrack::update(const comm::CoreTrajectoryMsg& msg) {
  const comm::SplineData& d = msg.spline;
  if (d.degree < 1 || d.degree > spline::kMaxDegree || !(std::isfinite(d.knot_span) && d.knot_span > 0.0) ||
      !std::isfinite(d.start_time) || d.control_points.cols() < d.degree + 1 || !d.control_points.allFinite()) {
    ++invalid_;
    return CoreUpdateStatus::kInvalid;
  }
  // Refuse stale / duplicate keys before copying the control points.
  const DroneId issuer = comm::issuer_of(msg);
  if (has_core_ && (msg.version < version_ || (msg.version == version_ && issuer <= issuer_))) {
    if (msg.version == version_ && issuer == issuer_) {
      ++duplicate_;
      return CoreUpdateStatus::kDuplicate;
    }
    if (issuer >= 0) {
      ++stale_;
      return CoreUpdateStatus::kStale;
    }
  }
  try {
    return update(msg.version, issuer,
                  spline::UniformBSpline(d.control_points, d.degree, d.knot_span, d.start_time));
  } catch (const Error&) {
    ++invalid_;
    return CoreUpdateStatus::kInvalid;
  }
}

}  // namespace vcore::formation
