#pragma once
/// @file boundary_search.hpp
/// Collaborative large-obstacle boundary search (paper section III-B,
/// Fig. 5): one pure finite state machine per drone. No I/O, no threads, no
/// clock: every event carries the shared-clock time `now` [s]; the outputs
/// are messages to send and one action for the agent.
///
/// States (Fig. 5): kWaiting -> kInitiation (this drone found a large
/// obstacle and sent activations along +/- the principal direction) or
/// kTransition (activated by another drone; searches near the endpoint in
/// its own map, forwards along the new principal direction when it finds no
/// free neighbours) -> kResolved (found free neighbours: p_b; the agent
/// re-plans the core through g_c = p_b + l_c v_d, v_d = unit(p_b - p_coll),
/// section III-C) -> broadcast BoundaryResolvedMsg -> kWaiting.
///
/// A search is identified by its key (initiation_time, initiator). Rules:
///  - Conflicts: the earlier key wins (ties: lower initiator id). A drone
///    busy with a search drops it for an activation with an earlier key and
///    rejects one with a later key (section III-B, last paragraph).
///  - Lifetime: every search ends for every drone at initiation_time +
///    search_timeout (shared clock). The initiator then reports
///    kUseFarthestEndpoint (section III-C, last paragraph: the endpoint
///    farthest from the collision point becomes the guide point); nobody
///    waits forever for a drone that never answers.
///  - Hops: an activation travels at most max_hops forwards.
///  - Resolutions (BoundaryResolvedMsg) are applied in any state and end the
///    current search. Of two resolutions E (earlier key) and L (later key), L
///    is a *successor* when L.initiation_time > E.resolution_time, otherwise
///    L competed with E and E wins. Hence the finally applied resolution
///    does not depend on the order in which the two arrive.
///    Two resolutions of the same search (both ends found a gap): the one
///    with the newer core wins, (core_version, sender) ordered as
///    formation::CoreTrack orders core updates, so the resolution a drone
///    applies is always the one whose core it holds.
///  - Duplicates: an activation of a search this drone has already finished,
///    or is already serving, is ignored; a duplicated resolution too.
#include <array>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <utility>
#include <vector>

#include "vcore/comm/messages.hpp"
#include "vcore/core/types.hpp"

namespace vcore::search {

/// Latest known positions of the other drones [m] (the FSM picks the
/// nearest one along a direction from them).
using PeerPositions = std::vector<std::pair<DroneId, Vec3>>;

enum class SearchState { kWaiting = 0, kInitiation, kTransition, kResolved };
const char* to_string(SearchState s) noexcept;
std::ostream& operator<<(std::ostream& os, SearchState s);

/// Identity of one search; ordered by time, then initiator (earliest wins).
struct SearchKey {
  double initiation_time = 0.0;  ///< shared clock [s]
  DroneId initiator = -1;
  bool valid() const noexcept { return initiator >= 0; }
};
bool operator<(const SearchKey& a, const SearchKey& b) noexcept;
bool operator==(const SearchKey& a, const SearchKey& b) noexcept;
inline bool operator!=(const SearchKey& a, const SearchKey& b) noexcept { return !(a == b); }
std::ostream& operator<<(std::ostream& os, const SearchKey& k);

struct BoundarySearchConfig {
  /// Lifetime of a search from its initiation time [s], > 0. After it the
  /// search is over for everyone (initiator: outcome unresolved).
  double search_timeout = 3.0;
  /// Time a transition drone waits for its agent's local result before it
  /// forwards as if nothing was found [s], > 0.
  double local_search_timeout = 0.5;
  /// Time a resolved drone waits for the agent's core re-plan before it
  /// gives up and returns to waiting [s], > 0.
  double resolve_timeout = 0.5;
  /// Largest number of forwards of one activation, >= 0.
  std::uint32_t max_hops = 6;
  /// A peer counts as "along" a direction when the angle between the
  /// direction and the vector to it is at most this [deg], in (0, 90].
  double direction_cone_deg = 75.0;
  /// l_c: distance of the core guide point g_c beyond p_b along v_d [m], > 0.
  /// The paper sets l_c = R (virtual-core penalty range, xi_max + 0.5 m).
  double core_guide_distance = 1.5;
  /// Only the horizontal part of directions is used (the paper's walls);
  /// false keeps them 3-D.
  bool horizontal_directions = true;
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// What the initiator's detector found (module obstacle, Alg. 1).
struct LargeObstacleReport {
  Vec3 collision_point = Vec3::Zero();      ///< where the core trajectory hits [m]
  Vec3 endpoint1 = Vec3::Zero();            ///< p_e1 [m]
  Vec3 endpoint2 = Vec3::Zero();            ///< p_e2 [m]
  Vec3 principal_direction = Vec3::UnitX(); ///< PCA direction of the frontiers (any sign)
};

/// The agent's answer to kSearchLocal (obstacle::find_boundary_point).
struct LocalSearchResult {
  bool found = false;                 ///< free neighbours near the endpoint
  Vec3 boundary_point = Vec3::Zero(); ///< p_b, centre of the free neighbours [m] (when found)
  /// New principal direction from this drone's own frontiers (zero: keep
  /// the received one). Its sign is irrelevant.
  Vec3 principal_direction = Vec3::Zero();
  /// Farther endpoint this drone saw on the search side (when has_endpoint).
  Vec3 endpoint = Vec3::Zero();
  bool has_endpoint = false;
};

enum class ActionKind {
  kNone = 0,
  /// Search the own map for free neighbours near `endpoint` along
  /// `direction`, then call on_local_result().
  kSearchLocal,
  /// This drone resolved the search: re-plan the core through
  /// `core_guide_point` (g_c), then call on_core_replanned().
  kReplanCore,
  /// Another drone resolved a search: use `boundary_point` and the new core
  /// (version `core_version`, arriving as CoreTrajectoryMsg) and re-plan.
  kApplyResolution,
  /// Nobody found free neighbours (initiator only): use `endpoint` (the one
  /// farthest from the collision point) as the guide point and slow down;
  /// detect again as the map grows.
  kUseFarthestEndpoint,
};
const char* to_string(ActionKind k) noexcept;
std::ostream& operator<<(std::ostream& os, ActionKind k);

struct SearchAction {
  ActionKind kind = ActionKind::kNone;
  SearchKey key;
  Vec3 collision_point = Vec3::Zero();
  Vec3 endpoint = Vec3::Zero();          ///< kSearchLocal, kUseFarthestEndpoint
  Vec3 direction = Vec3::Zero();         ///< kSearchLocal: unit search direction
  Vec3 boundary_point = Vec3::Zero();    ///< p_b (kReplanCore, kApplyResolution)
  Vec3 core_guide_point = Vec3::Zero();  ///< g_c (kReplanCore, kApplyResolution)
  DroneId resolver = -1;                 ///< kApplyResolution
  std::uint32_t core_version = 0;        ///< kApplyResolution
};

/// Why an event did (or did not) change the machine.
enum class SearchEvent {
  kNone = 0,
  kInitiated,          ///< initiate(): activations sent
  kBusy,               ///< initiate() while not waiting: ignored
  kAccepted,           ///< activation accepted (new search, or an earlier one took over)
  kNotAddressed,       ///< activation for another drone
  kDuplicate,          ///< activation / resolution already known
  kRejectedConflict,   ///< activation with a later key than the current search
  kStale,              ///< activation of a finished, expired or superseded search; hops exceeded
  kForwarded,          ///< not found locally: activation(s) forwarded
  kChainEnded,         ///< not found locally and nobody to forward to (or hops exhausted)
  kResolvedLocally,    ///< free neighbours found: kReplanCore
  kBroadcast,          ///< on_core_replanned(): BoundaryResolvedMsg out
  kApplied,            ///< a resolution was applied
  kSuperseded,         ///< a resolution lost to the one applied before
  kUnresolved,         ///< initiator: lifetime over without resolution (or no peers)
  kTimedOut,           ///< non-initiator: lifetime over, or resolve_timeout
  kIgnored,            ///< call not valid in this state (e.g. stale local result)
};
const char* to_string(SearchEvent e) noexcept;
std::ostream& operator<<(std::ostream& os, SearchEvent e);

struct SearchOutput {
  SearchEvent event = SearchEvent::kNone;
  SearchState state = SearchState::kWaiting;     ///< state after the event
  std::vector<comm::ActivationMsg> activations;  ///< addressed messages to send
  std::optional<comm::BoundaryResolvedMsg> broadcast;  ///< to every drone
  SearchAction action;
};

class BoundarySearch {
 public:
  /// @throws ConfigError for an invalid config or a negative id.
  BoundarySearch(DroneId self, const BoundarySearchConfig& config = {});

  /// This drone detected a large obstacle (Alg. 1). From kWaiting only
  /// (otherwise kBusy). Sends activations to the nearest peer along +d and
  /// -d. A side with no peer beyond this drone is searched by this drone
  /// itself (action kSearchLocal toward that side's endpoint; answer with
  /// on_local_result()). With no peer at all and no gap found locally the
  /// outcome is kUnresolved at once.
  SearchOutput initiate(double now, const LargeObstacleReport& report, const Vec3& self_position,
                        const PeerPositions& peers);
  /// An activation arrived (any receiver; others' are ignored).
  SearchOutput on_activation(const comm::ActivationMsg& msg, double now);
  /// The agent's answer to kSearchLocal (ignored unless awaited).
  /// When not found, forwards along the new principal direction.
  SearchOutput on_local_result(double now, const LocalSearchResult& result, const Vec3& self_position,
                               const PeerPositions& peers);
  /// The agent re-planned the core (after kReplanCore): broadcast and wait.
  SearchOutput on_core_replanned(double now, std::uint32_t core_version);
  /// A BoundaryResolvedMsg arrived.
  SearchOutput on_resolved(const comm::BoundaryResolvedMsg& msg, double now);
  /// Time-outs. Call every step; allocates nothing unless it sends.
  SearchOutput tick(double now, const Vec3& self_position, const PeerPositions& peers);

  SearchState state() const noexcept { return state_; }
  /// Key of the search this drone serves (invalid in kWaiting).
  const SearchKey& current_key() const noexcept { return cur_.key; }
  /// Key of the last resolution applied or broadcast (invalid before).
  SearchKey last_resolution_key() const noexcept { return applied_ ? applied_->key : SearchKey{}; }
  /// p_b of the last resolution applied or broadcast.
  Vec3 last_boundary_point() const noexcept { return applied_ ? applied_->boundary_point : Vec3::Zero(); }
  DroneId id() const noexcept { return self_; }
  const BoundarySearchConfig& config() const noexcept { return config_; }

  /// Nearest peer within the direction cone of `direction` from `from`,
  /// skipping the ids in `exclude` (-1 entries ignored); -1 when none.
  DroneId nearest_along(const Vec3& from, const Vec3& direction, const PeerPositions& peers,
                        std::array<DroneId, 3> exclude) const;

 private:
  struct Current {
    SearchKey key;
    Vec3 collision_point = Vec3::Zero();
    Vec3 endpoint1 = Vec3::Zero();
    Vec3 endpoint2 = Vec3::Zero();
    Vec3 direction = Vec3::Zero();  ///< search direction of this drone (transition) / +d (initiator)
    std::uint32_t hops = 0;
    DroneId activated_by = -1;
    bool alone = false;  ///< initiator with nobody to ask: its own local search decides
    bool awaiting_local = false;
    double local_deadline = 0.0;
    Vec3 boundary_point = Vec3::Zero();
    Vec3 core_guide_point = Vec3::Zero();
    double resolve_deadline = 0.0;
  };
  /// A resolution applied (or pending) and what ranks it.
  struct Resolution {
    SearchKey key;
    double resolution_time = 0.0;  ///< shared clock [s]
    Vec3 boundary_point = Vec3::Zero();
    std::uint32_t core_version = 0;  ///< version of the resolver's core
    DroneId sender = -1;
  };
  /// Does resolution `in` replace `incumbent` (rules in the file comment)?
  static bool wins(const Resolution& in, const Resolution& incumbent) noexcept;

  SearchOutput out(SearchEvent e) const;
  Vec3 flatten(const Vec3& d) const;
  void end_current();
  bool is_ended(const SearchKey& k) const;
  bool expired(const SearchKey& k, double now) const;
  /// Activations forwarded along `dir` from here (shared by initiate and forwarding).
  bool add_activation(SearchOutput& o, const Vec3& from, const Vec3& dir, std::uint32_t hops,
                      const PeerPositions& peers) const;
  /// Initiator: end the current search as unresolved (farthest endpoint).
  SearchOutput unresolved();
  SearchOutput forward(double now, const Vec3& self_position, const PeerPositions& peers);

  DroneId self_;
  BoundarySearchConfig config_;
  double cos_cone_ = 0.0;
  SearchState state_ = SearchState::kWaiting;
  Current cur_;
  std::optional<Resolution> applied_;
  std::array<SearchKey, 8> ended_{};  ///< ring of recently finished searches
  std::size_t ended_next_ = 0;
};

}  // namespace vcore::search
