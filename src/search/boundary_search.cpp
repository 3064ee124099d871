// Boundary-search state machine (paper section III-B); see the header for
// the rules. Every branch returns a SearchOutput; nothing here throws after
// construction, reads a clock or allocates unless it sends a message.
#include "vcore/search/boundary_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>

#include "vcore/core/error.hpp"

namespace vcore::search {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTiny = 1e-9;
}  // namespace

// ---------------------------------------------------------------- strings
const char* to_string(SearchState s) noexcept {
  switch (s) {
    case SearchState::kWaiting: return "waiting";
    case SearchState::kInitiation: return "initiation";
    case SearchState::kTransition: return "transition";
    case SearchState::kResolved: return "resolved";
  }
  return "unknown";
}
std::ostream& operator<<(std::ostream& os, SearchState s) { return os << to_string(s); }

const char* to_string(ActionKind k) noexcept {
  switch (k) {
    case ActionKind::kNone: return "none";
    case ActionKind::kSearchLocal: return "search_local";
    case ActionKind::kReplanCore: return "replan_core";
    case ActionKind::kApplyResolution: return "apply_resolution";
    case ActionKind::kUseFarthestEndpoint: return "use_farthest_endpoint";
  }
  return "unknown";
}
std::ostream& operator<<(std::ostream& os, ActionKind k) { return os << to_string(k); }

const char* to_string(SearchEvent e) noexcept {
  switch (e) {
    case SearchEvent::kNone: return "none";
    case SearchEvent::kInitiated: return "initiated";
    case SearchEvent::kBusy: return "busy";
    case SearchEvent::kAccepted: return "accepted";
    case SearchEvent::kNotAddressed: return "not_addressed";
    case SearchEvent::kDuplicate: return "duplicate";
    case SearchEvent::kRejectedConflict: return "rejected_conflict";
    case SearchEvent::kStale: return "stale";
    case SearchEvent::kForwarded: return "forwarded";
    case SearchEvent::kChainEnded: return "chain_ended";
    case SearchEvent::kResolvedLocally: return "resolved_locally";
    case SearchEvent::kBroadcast: return "broadcast";
    case SearchEvent::kApplied: return "applied";
    case SearchEvent::kSuperseded: return "superseded";
    case SearchEvent::kUnresolved: return "unresolved";
    case SearchEvent::kTimedOut: return "timed_out";
    case SearchEvent::kIgnored: return "ignored";
  }
  return "unknown";
}
std::ostream& operator<<(std::ostream& os, SearchEvent e) { return os << to_string(e); }

bool operator<(const SearchKey& a, const SearchKey& b) noexcept {
  if (a.initiation_time != b.initiation_time) return a.initiation_time < b.initiation_time;
  return a.initiator < b.initiator;
}
bool operator==(const SearchKey& a, const SearchKey& b) noexcept {
  return a.initiation_time == b.initiation_time && a.initiator == b.initiator;
}
std::ostream& operator<<(std::ostream& os, const SearchKey& k) {
  return os << "(t=" << k.initiation_time << ", initiator=" << k.initiator << ")";
}

void BoundarySearchConfig::validate() const {
  require(std::isfinite(search_timeout) && search_timeout > 0.0, "BoundarySearchConfig.search_timeout",
          search_timeout, "must be finite and > 0");
  require(std::isfinite(local_search_timeout) && local_search_timeout > 0.0,
          "BoundarySearchConfig.local_search_timeout", local_search_timeout, "must be finite and > 0");
  require(std::isfinite(resolve_timeout) && resolve_timeout > 0.0, "BoundarySearchConfig.resolve_timeout",
          resolve_timeout, "must be finite and > 0");
  require(std::isfinite(direction_cone_deg) && direction_cone_deg > 0.0 && direction_cone_deg <= 90.0,
          "BoundarySearchConfig.direction_cone_deg", direction_cone_deg, "must be in (0, 90]");
  require(std::isfinite(core_guide_distance) && core_guide_distance > 0.0,
          "BoundarySearchConfig.core_guide_distance", core_guide_distance, "must be finite and > 0");
}

// ---------------------------------------------------------------- helpers
BoundarySearch::BoundarySearch(DroneId self, const BoundarySearchConfig& config)
    : self_(self), config_(config) {
  config_.validate();
  require(self >= 0, "BoundarySearch.self", self, "drone id must be >= 0");
  cos_cone_ = std::cos(config_.direction_cone_deg * kPi / 180.0) - 1e-12;
}

SearchOutput BoundarySearch::out(SearchEvent e) const {
  SearchOutput o;
  o.event = e;
  o.state = state_;
  return o;
}

Vec3 BoundarySearch::flatten(const Vec3& d) const {
  Vec3 r = d;
  if (config_.horizontal_directions) r.z() = 0.0;
  return r;
}

void BoundarySearch::end_current() {
  if (cur_.key.valid()) {
    ended_[ended_next_] = cur_.key;
    ended_next_ = (ended_next_ + 1) % ended_.size();
  }
  cur_ = Current{};
  state_ = SearchState::kWaiting;
}

bool BoundarySearch::is_ended(const SearchKey& k) const {
  for (const auto& e : ended_)
    if (e.valid() && e == k) return true;
  return applied_ && applied_->key == k;
}

bool BoundarySearch::expired(const SearchKey& k, double now) const {
  return now > k.initiation_time + config_.search_timeout;
}

DroneId BoundarySearch::nearest_along(const Vec3& from, const Vec3& direction, const PeerPositions& peers,
                                      std::array<DroneId, 3> exclude) const {
  const Vec3 dir = flatten(direction);
  const double dn = dir.norm();
  if (!(dn > kTiny)) return -1;
  DroneId best = -1;
  double best_dist = 0.0;
  for (const auto& [id, pos] : peers) {
    if (id == self_ || id == exclude[0] || id == exclude[1] || id == exclude[2]) continue;
    const Vec3 v = flatten(pos - from);
    const double dist = v.norm();
    if (!(dist > kTiny)) continue;
    if (v.dot(dir) / (dist * dn) < cos_cone_) continue;
    if (best < 0 || dist < best_dist || (dist == best_dist && id < best)) {
      best = id;
      best_dist = dist;
    }
  }
  return best;
}

bool BoundarySearch::add_activation(SearchOutput& o, const Vec3& from, const Vec3& dir, std::uint32_t hops,
                                    const PeerPositions& peers) const {
  const DroneId target = nearest_along(from, dir, peers, {cur_.activated_by, cur_.key.initiator, -1});
  if (target < 0) return false;
  comm::ActivationMsg m;
  m.sender = self_;
  m.receiver = target;
  m.initiator = cur_.key.initiator;
  m.initiation_time = cur_.key.initiation_time;
  m.collision_point = cur_.collision_point;
  m.endpoint1 = cur_.endpoint1;
  m.endpoint2 = cur_.endpoint2;
  m.search_direction = dir;
  m.hops = hops;
  o.activations.push_back(m);
  return true;
}

// ---------------------------------------------------------------- events
SearchOutput BoundarySearch::initiate(double now, const LargeObstacleReport& report, const Vec3& self_position,
                                      const PeerPositions& peers) {
  if (state_ != SearchState::kWaiting) return out(SearchEvent::kBusy);
  const SearchKey key{now, self_};
  if (is_ended(key)) return out(SearchEvent::kBusy);
  Vec3 d = flatten(report.principal_direction);
  if (!(d.norm() > kTiny)) d = flatten(report.endpoint1 - report.endpoint2);
  cur_ = Current{};
  cur_.key = key;
  cur_.collision_point = report.collision_point;
  cur_.endpoint1 = report.endpoint1;
  cur_.endpoint2 = report.endpoint2;
  cur_.activated_by = self_;
  SearchOutput o;
  bool plus = false, minus = false;
  if (d.norm() > kTiny) {
    d.normalize();
    cur_.direction = d;
    plus = add_activation(o, self_position, d, 0, peers);
    minus = add_activation(o, self_position, -d, 0, peers);
  }
  if (d.norm() > kTiny && (!plus || !minus)) {
    // Nobody beyond us on a side: we are the nearest drone to that end and
    // search it ourselves (both missing: the end nearer to us first).
    Vec3 side = !plus ? d : Vec3(-d);
    if (!plus && !minus) {
      const double n1 = (report.endpoint1 - self_position).norm(), n2 = (report.endpoint2 - self_position).norm();
      const Vec3& near = n1 <= n2 ? report.endpoint1 : report.endpoint2;
      side = flatten(near - report.collision_point).dot(d) >= 0.0 ? d : Vec3(-d);
    }
    const double p1 = (report.endpoint1 - report.collision_point).dot(side);
    const double p2 = (report.endpoint2 - report.collision_point).dot(side);
    cur_.alone = o.activations.empty();
    state_ = SearchState::kInitiation;
    o.event = SearchEvent::kInitiated;
    o.state = state_;
    o.action.kind = ActionKind::kSearchLocal;
    o.action.key = key;
    o.action.collision_point = cur_.collision_point;
    o.action.endpoint = p1 >= p2 ? report.endpoint1 : report.endpoint2;
    o.action.direction = side;
    return o;
  }
  // No direction to search along (degenerate report): over at once.
  if (o.activations.empty()) return unresolved();
  state_ = SearchState::kInitiation;
  o.event = SearchEvent::kInitiated;
  o.state = state_;
  return o;
}

SearchOutput BoundarySearch::on_activation(const comm::ActivationMsg& msg, double now) {
  if ((msg.receiver != self_ && msg.receiver != comm::kBroadcast) || msg.sender == self_)
    return out(SearchEvent::kNotAddressed);
  const SearchKey key{msg.initiation_time, msg.initiator};
  if (!key.valid()) return out(SearchEvent::kStale);
  if (state_ != SearchState::kWaiting && key == cur_.key) return out(SearchEvent::kDuplicate);
  if (is_ended(key)) return out(SearchEvent::kDuplicate);
  if (expired(key, now) || msg.hops > config_.max_hops) return out(SearchEvent::kStale);
  // A search that competed with the resolution applied last (initiated
  // before it was broadcast, later key) lost.
  if (applied_ && applied_->key < key && key.initiation_time <= applied_->resolution_time)
    return out(SearchEvent::kStale);
  if (state_ != SearchState::kWaiting && !(key < cur_.key)) return out(SearchEvent::kRejectedConflict);

  if (state_ != SearchState::kWaiting) end_current();  // an earlier search takes over
  Vec3 dir = flatten(msg.search_direction);
  if (!(dir.norm() > kTiny)) dir = flatten(msg.endpoint1 - msg.endpoint2);
  if (dir.norm() > kTiny) dir.normalize();
  cur_ = Current{};
  cur_.key = key;
  cur_.collision_point = msg.collision_point;
  cur_.endpoint1 = msg.endpoint1;
  cur_.endpoint2 = msg.endpoint2;
  cur_.direction = dir;
  cur_.hops = msg.hops;
  cur_.activated_by = msg.sender;
  cur_.awaiting_local = true;
  cur_.local_deadline = now + config_.local_search_timeout;
  state_ = SearchState::kTransition;

  SearchOutput o = out(SearchEvent::kAccepted);
  o.action.kind = ActionKind::kSearchLocal;
  o.action.key = key;
  o.action.collision_point = cur_.collision_point;
  o.action.direction = dir;
  // Search near the endpoint on the side of the search direction.
  o.action.endpoint = (cur_.endpoint1 - cur_.collision_point).dot(dir) >= (cur_.endpoint2 - cur_.collision_point).dot(dir)
                          ? cur_.endpoint1
                          : cur_.endpoint2;
  return o;
}

SearchOutput BoundarySearch::forward(double /*now*/, const Vec3& self_position, const PeerPositions& peers) {
  cur_.awaiting_local = false;
  SearchOutput o;
  const std::uint32_t next_hops = cur_.hops + 1;
  if (next_hops <= config_.max_hops && add_activation(o, self_position, cur_.direction, next_hops, peers)) {
    o.event = SearchEvent::kForwarded;
  } else {
    o.event = SearchEvent::kChainEnded;  // stay in transition until the lifetime ends
  }
  o.state = state_;
  return o;
}

SearchOutput BoundarySearch::on_local_result(double now, const LocalSearchResult& result,
                                             const Vec3& self_position, const PeerPositions& peers) {
  const bool awaited = state_ == SearchState::kTransition && cur_.awaiting_local;
  const bool initiator_found = state_ == SearchState::kInitiation && result.found;
  if (state_ == SearchState::kInitiation && !result.found && cur_.alone && !expired(cur_.key, now)) {
    // The initiator searched its only side itself and nobody else is asked.
    return unresolved();
  }
  if (!awaited && !initiator_found) return out(SearchEvent::kIgnored);
  if (expired(cur_.key, now)) return tick(now, self_position, peers);

  if (result.found && result.boundary_point.allFinite()) {
    cur_.awaiting_local = false;
    cur_.boundary_point = result.boundary_point;
    // Section III-C: v_d from the collision point to p_b; g_c = p_b + l_c v_d.
    Vec3 vd = flatten(result.boundary_point - cur_.collision_point);
    if (!(vd.norm() > kTiny)) vd = cur_.direction;
    if (vd.norm() > kTiny) vd.normalize();
    cur_.core_guide_point = result.boundary_point + config_.core_guide_distance * vd;
    cur_.resolve_deadline = now + config_.resolve_timeout;
    state_ = SearchState::kResolved;
    SearchOutput o = out(SearchEvent::kResolvedLocally);
    o.action.kind = ActionKind::kReplanCore;
    o.action.key = cur_.key;
    o.action.collision_point = cur_.collision_point;
    o.action.boundary_point = cur_.boundary_point;
    o.action.core_guide_point = cur_.core_guide_point;
    o.action.direction = vd;
    return o;
  }
  // Not found: continue along the new principal direction (kept on the
  // side of the received search direction).
  Vec3 nd = flatten(result.principal_direction);
  if (nd.allFinite() && nd.norm() > kTiny) {
    nd.normalize();
    if (nd.dot(cur_.direction) < 0.0) nd = -nd;
    cur_.direction = nd;
  }
  if (result.has_endpoint && result.endpoint.allFinite()) {
    const double p1 = (cur_.endpoint1 - cur_.collision_point).dot(cur_.direction);
    const double p2 = (cur_.endpoint2 - cur_.collision_point).dot(cur_.direction);
    (p1 >= p2 ? cur_.endpoint1 : cur_.endpoint2) = result.endpoint;
  }
  return forward(now, self_position, peers);
}

SearchOutput BoundarySearch::on_core_replanned(double now, std::uint32_t core_version) {
  if (state_ != SearchState::kResolved) return out(SearchEvent::kIgnored);
  comm::BoundaryResolvedMsg m;
  m.sender = self_;
  m.initiator = cur_.key.initiator;
  m.initiation_time = cur_.key.initiation_time;
  m.collision_point = cur_.collision_point;
  m.boundary_point = cur_.boundary_point;
  m.core_guide_point = cur_.core_guide_point;
  m.core_version = core_version;
  m.resolution_time = std::max(now, cur_.key.initiation_time);
  applied_ = Resolution{cur_.key, m.resolution_time, cur_.boundary_point, core_version, self_};
  end_current();
  SearchOutput o = out(SearchEvent::kBroadcast);
  o.broadcast = m;
  return o;
}

bool BoundarySearch::wins(const Resolution& in, const Resolution& incumbent) noexcept {
  if (in.key == incumbent.key) {
    // Both ends resolved the same search: the newer core wins, ordered as
    // formation::CoreTrack orders core updates (version, then issuer), so
    // every drone flies the core of the resolution it applied.
    if (in.core_version != incumbent.core_version) return in.core_version > incumbent.core_version;
    return in.sender > incumbent.sender;
  }
  if (incumbent.key < in.key) return in.key.initiation_time > incumbent.resolution_time;  // successor
  return incumbent.key.initiation_time <= in.resolution_time;  // the incumbent competed: earliest wins
}

SearchOutput BoundarySearch::on_resolved(const comm::BoundaryResolvedMsg& msg, double now) {
  if (msg.sender == self_) return out(SearchEvent::kDuplicate);
  const SearchKey key{msg.initiation_time, msg.initiator};
  if (!key.valid() || !msg.boundary_point.allFinite()) return out(SearchEvent::kStale);
  const Resolution in{key, std::max(msg.resolution_time, msg.initiation_time), msg.boundary_point,
                      msg.core_version, msg.sender};
  if (applied_) {
    if (applied_->key == key && applied_->sender == msg.sender) return out(SearchEvent::kDuplicate);
    if (!wins(in, *applied_)) return out(SearchEvent::kSuperseded);
  }
  if (state_ == SearchState::kResolved) {
    // Our own resolution is pending: it counts as broadcast now, with a
    // core newer than any received so far (the agent re-plans it next).
    const Resolution own{cur_.key, std::max(now, cur_.key.initiation_time), cur_.boundary_point,
                         std::numeric_limits<std::uint32_t>::max(), self_};
    if (!wins(in, own)) return out(SearchEvent::kSuperseded);
  }
  applied_ = in;
  if (state_ != SearchState::kWaiting) end_current();
  SearchOutput o = out(SearchEvent::kApplied);
  o.action.kind = ActionKind::kApplyResolution;
  o.action.key = key;
  o.action.collision_point = msg.collision_point;
  o.action.boundary_point = msg.boundary_point;
  o.action.core_guide_point = msg.core_guide_point;
  o.action.resolver = msg.sender;
  o.action.core_version = msg.core_version;
  return o;
}

SearchOutput BoundarySearch::unresolved() {
  SearchOutput o;
  o.event = SearchEvent::kUnresolved;
  o.action.kind = ActionKind::kUseFarthestEndpoint;
  o.action.key = cur_.key;
  o.action.collision_point = cur_.collision_point;
  o.action.endpoint = (cur_.endpoint1 - cur_.collision_point).norm() >= (cur_.endpoint2 - cur_.collision_point).norm()
                          ? cur_.endpoint1
                          : cur_.endpoint2;
  end_current();
  o.state = state_;
  return o;
}

SearchOutput BoundarySearch::tick(double now, const Vec3& self_position, const PeerPositions& peers) {
  switch (state_) {
    case SearchState::kWaiting:
      return out(SearchEvent::kNone);
    case SearchState::kResolved:
      if (now >= cur_.resolve_deadline) {
        end_current();
        return out(SearchEvent::kTimedOut);
      }
      return out(SearchEvent::kNone);
    case SearchState::kInitiation:
      if (expired(cur_.key, now)) return unresolved();
      return out(SearchEvent::kNone);
    case SearchState::kTransition:
      if (expired(cur_.key, now)) {
        end_current();
        return out(SearchEvent::kTimedOut);
      }
      if (cur_.awaiting_local && now >= cur_.local_deadline) return forward(now, self_position, peers);
      return out(SearchEvent::kNone);
  }
  return out(SearchEvent::kNone);
}

}  // namespace vcore::search
