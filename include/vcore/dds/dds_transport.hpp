#pragma once
/// @file dds_transport.hpp
/// comm::Transport over Eclipse Cyclone DDS, target vcore::dds (use:
/// docs/integration.md, "Cyclone DDS").
///
/// One participant per transport, one topic per message kind, keyed by the
/// sending drone's id (`@key long sender`, src/dds/idl/vcore_msgs.idl).
/// Names follow the ROS 2 conventions, so a ROS 2 node sees topic
/// `/vcore/<kind>` (DDS name `rt/vcore/<kind>`) with type
/// `vcore_msgs::msg::dds_::<Name>_`:
///
/// | kind       | DDS topic              | DDS type                                    | default QoS |
/// |------------|------------------------|---------------------------------------------|-------------|
/// | trajectory | rt/vcore/trajectory    | vcore_msgs::msg::dds_::Trajectory_          | reliable, transient-local, keep-last 1 per drone |
/// | core       | rt/vcore/core          | vcore_msgs::msg::dds_::CoreTrajectory_      | reliable, transient-local, keep-last 1 per drone |
/// | activation | rt/vcore/activation    | vcore_msgs::msg::dds_::Activation_          | reliable, volatile, keep-last 64 per drone |
/// | resolved   | rt/vcore/resolved      | vcore_msgs::msg::dds_::BoundaryResolved_    | reliable, volatile, keep-last 64 per drone |
/// | state      | rt/vcore/state         | vcore_msgs::msg::dds_::State_               | reliable, volatile, keep-last 1 per drone |
///
/// Why reliable everywhere: with keep-last 1 a newer sample replaces an
/// unacknowledged one in the writer, so reliability adds repair of the latest
/// value only, never a backlog of stale ones; and a reliable writer matches
/// both reliable and best-effort readers. Writers of every kind are
/// compatible with ROS 2's default subscription QoS (reliable, volatile).
///
/// Every received sample is converted, filtered (own samples, activations
/// addressed to another drone) and validated with comm::validate(); refused
/// ones are counted in stats() and never delivered.
///
/// The library owns no threads, but Cyclone DDS runs its own (receive,
/// discovery, lease) inside the participant.
#include <cstdint>
#include <string>
#include <vector>

#include "vcore/comm/transport.hpp"
#include "vcore/comm/validate.hpp"

namespace vcore::dds {

/// Cyclone DDS configuration that keeps all traffic on the loopback
/// interface (unicast, localhost as the only peer). Use it for every test and
/// demo on one machine: as CYCLONEDDS_URI or as DdsConfig::cyclone_config.
inline constexpr const char* kLoopbackConfig =
    "<General><Interfaces><NetworkInterface name=\"lo\" multicast=\"false\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"localhost\"/></Peers></Discovery>";

/// QoS of one topic (applied to its writer and its reader).
struct TopicQos {
  /// RELIABLE (true) or BEST_EFFORT (false).
  bool reliable = true;
  /// TRANSIENT_LOCAL (true: late joiners get the writer's history) or VOLATILE.
  bool transient_local = false;
  /// KEEP_LAST depth per drone (per key instance); 0 means KEEP_ALL.
  int depth = 1;
};

struct DdsConfig {
  /// DDS domain id (0 .. 230). Use one per test.
  int domain_id = 0;
  /// Our drone id: our own samples are dropped on receipt and activations
  /// addressed to another drone are not delivered. A negative id makes a
  /// monitor: nothing is dropped by id (it sees every activation).
  DroneId self_id = 0;
  /// Bounds every received message must satisfy (num_drones = swarm size).
  comm::ValidationLimits limits{};
  /// Prefix of every topic name; "rt/" makes them ROS 2 topics.
  std::string topic_prefix = "rt/vcore/";
  /// Cyclone DDS XML configuration of the domain (e.g. kLoopbackConfig).
  /// Empty: Cyclone reads CYCLONEDDS_URI from the environment. Applies only
  /// if this process has no participant on `domain_id` yet.
  std::string cyclone_config;
  /// Latest trajectory of every drone; reliable keep-last 1: a newer replan
  /// replaces an unacknowledged older one, so nothing stale is resent, and
  /// transient-local hands a late joiner the latest trajectory of each drone.
  TopicQos trajectory{true, true, 1};
  /// Latest core trajectory of every issuer (the agent orders versions).
  TopicQos core{true, true, 1};
  /// Boundary-search activations: every one matters, none is stale-replayed.
  TopicQos activation{true, false, 64};
  /// Boundary-resolved broadcasts: as activation.
  TopicQos resolved{true, false, 64};
  /// Telemetry: latest state wins. Reliable keep-last 1 never resends a
  /// superseded state, and a reliable writer also serves best-effort readers
  /// (ROS 2 sensor-data QoS) while a best-effort writer would match no
  /// reliable reader (ROS 2 default QoS). Set reliable = false on a radio
  /// where acknowledgements cost too much.
  TopicQos state{true, false, 1};
  /// Samples taken from one reader per dds_take call (1 .. 256).
  int take_batch = 32;
};

/// Throws vcore::ConfigError naming the field (domain_id, limits.*,
/// depths, take_batch, topic_prefix).
void check_config(const DdsConfig& config);

/// DDS topic name of a kind: prefix + to_string(kind), e.g. "rt/vcore/core".
std::string topic_name(const std::string& prefix, comm::MessageKind kind);
/// DDS type name of a kind, e.g. "vcore_msgs::msg::dds_::CoreTrajectory_".
const char* type_name(comm::MessageKind kind) noexcept;

/// Counters of the transport itself (validation counts are in stats()).
struct DdsCounters {
  std::uint64_t published = 0;        ///< samples written
  std::uint64_t publish_failures = 0; ///< dds_write errors (message dropped)
  std::uint64_t own_ignored = 0;      ///< received samples whose sender is self_id
  std::uint64_t not_addressed = 0;    ///< activations addressed to another drone
  std::uint64_t take_failures = 0;    ///< dds_take errors
};

class DdsTransport final : public comm::Transport {
 public:
  /// Creates the participant, topics, writers and readers. Throws
  /// ConfigError on a bad config, BackendError when Cyclone DDS fails.
  explicit DdsTransport(const DdsConfig& config);
  ~DdsTransport() override;
  DdsTransport(const DdsTransport&) = delete;
  DdsTransport& operator=(const DdsTransport&) = delete;

  /// Writes `msg` on its kind's topic. Never throws; a failure is counted
  /// in counters().publish_failures. Addressed activations go to every
  /// reader; receivers drop those not addressed to them.
  void publish(const comm::Message& msg) override;

  /// Takes every available sample of every kind without blocking, drops
  /// our own, validates the rest and appends the accepted ones to `out`,
  /// ordered by source timestamp. Returns the number appended. Never throws.
  std::size_t receive(std::vector<comm::Message>& out) override;

  /// Accepted / refused counts of received messages by kind and reason.
  const comm::MessageStats& stats() const noexcept { return stats_; }
  const DdsCounters& counters() const noexcept { return counters_; }
  const DdsConfig& config() const noexcept { return config_; }

  /// Remote readers matched by our writer of `kind` (discovery progress).
  int matched_readers(comm::MessageKind kind) const noexcept;
  /// Remote writers matched by our reader of `kind`.
  int matched_writers(comm::MessageKind kind) const noexcept;

 private:
  struct Received;
  void release() noexcept;
  DdsConfig config_;
  comm::MessageStats stats_;
  DdsCounters counters_;
  std::int32_t participant_ = 0;
  std::int32_t writers_[comm::kNumMessageKinds] = {};
  std::int32_t readers_[comm::kNumMessageKinds] = {};
  std::vector<Received> scratch_;  // reused by receive()
  bool owns_domain_ref_ = false;
};

}  // namespace vcore::dds
