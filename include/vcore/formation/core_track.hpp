#pragma once
/// @file core_track.hpp
/// Each drone's copy of the current virtual-core trajectory (section II-A:
/// planned by one drone and published to all; section III-B: a core
/// re-plan replaces it everywhere).
///
/// Versioning. Core trajectories are ordered by the key (version, issuer),
/// lexicographically: a larger version wins, and two re-plans issued with the
/// same version by different drones are ordered by issuer id, so every drone
/// converges on the same core whatever the arrival order. An update is
/// applied only when its key is strictly greater than the current one: a late
/// message (smaller key) is refused as stale, the same key again as a
/// duplicate (the first copy wins, even if the payload differs). Versions do
/// not wrap around. The first valid update is always applied.
#include <cstdint>
#include <iosfwd>

#include "vcore/comm/messages.hpp"
#include "vcore/core/types.hpp"
#include "vcore/spline/uniform_bspline.hpp"

namespace vcore::formation {

enum class CoreUpdateStatus {
  kApplied,    ///< the new core replaces the old one
  kStale,      ///< (version, issuer) older than the current core: refused
  kDuplicate,  ///< same (version, issuer) as the current core: refused
  kInvalid,    ///< empty spline or negative issuer id: refused
};
const char* to_string(CoreUpdateStatus s) noexcept;
std::ostream& operator<<(std::ostream& os, CoreUpdateStatus s);

class CoreTrack {
 public:
  /// Apply or refuse a core trajectory (see the file comment). O(N) copy
  /// of the control points on apply; never throws for a refused update.
  CoreUpdateStatus update(std::uint32_t version, DroneId issuer, const spline::UniformBSpline& core);
  /// The same for a received message (issuer = comm::issuer_of(msg)). A spline that does
  /// not form a valid UniformBSpline (degree, knot span, sizes, non-finite
  /// values) is refused as kInvalid. Never throws.
  CoreUpdateStatus update(const comm::CoreTrajectoryMsg& msg);

  bool has_core() const noexcept { return has_core_; }
  /// The current core. Precondition: has_core().
  const spline::UniformBSpline& core() const noexcept { return core_; }
  std::uint32_t version() const noexcept { return version_; }
  DroneId issuer() const noexcept { return issuer_; }
  /// Version a drone re-planning the core should publish: version() + 1
  /// (0 before any core).
  std::uint32_t next_version() const noexcept { return has_core_ ? version_ + 1 : 0; }

  /// Counters of updates by outcome.
  std::uint64_t applied_count() const noexcept { return applied_; }
  std::uint64_t stale_count() const noexcept { return stale_; }
  std::uint64_t duplicate_count() const noexcept { return duplicate_; }
  std::uint64_t invalid_count() const noexcept { return invalid_; }

 private:
  spline::UniformBSpline core_;
  bool has_core_ = false;
  std::uint32_t version_ = 0;
  DroneId issuer_ = 0;
  std::uint64_t applied_ = 0, stale_ = 0, duplicate_ = 0, invalid_ = 0;
};

}  // namespace vcore::formation
