#include "vcore/formation/core_track.hpp"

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

}  // namespace vcore::formation
