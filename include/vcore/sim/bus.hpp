#pragma once
/// @file bus.hpp
/// The simulator's in-process message bus: every message between planners
/// goes through it, with the scenario's one-way latency, independent drop
/// per message and receiver, and an optional range limit. Each drone sees
/// it through its own comm::Transport endpoint.
#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <vector>

#include "vcore/comm/transport.hpp"

namespace vcore::sim {

struct BusConfig {
  double latency_s = 0.0;   ///< one-way delay of every message [s], >= 0
  double drop_rate = 0.0;   ///< probability a message is lost, per receiver, in [0, 1]
  double range_m = 0.0;     ///< > 0: receivers farther than this get nothing [m]
  std::uint64_t seed = 1;   ///< seed of the drop draws
};

class Bus {
 public:
  Bus(int num_drones, const BusConfig& config);

  /// Shell-side clock and positions (for latency and range); call before
  /// publishing/receiving in each step.
  void set_time(double now) { now_ = now; }
  void set_position(DroneId id, const Vec3& p) { positions_.at(id) = p; }

  /// Endpoint of drone `id` (owned by the bus).
  comm::Transport& endpoint(DroneId id) { return *endpoints_.at(id); }

  /// A muted drone sends and receives nothing (a `silent` or `down`
  /// fault): its messages are counted as muted, what waits for it is
  /// discarded (also counted as muted).
  void set_muted(DroneId id, bool muted);
  bool muted(DroneId id) const { return muted_.at(static_cast<std::size_t>(id)); }

  std::uint64_t sent() const noexcept { return sent_; }
  std::uint64_t muted_messages() const noexcept { return muted_count_; }
  std::uint64_t delivered() const noexcept { return delivered_; }
  std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  struct Pending {
    double due;
    std::uint64_t order;
    comm::Message msg;
  };
  class Endpoint;
  void publish_from(DroneId from, const comm::Message& msg);
  std::size_t receive_for(DroneId to, std::vector<comm::Message>& out);

  BusConfig config_;
  double now_ = 0.0;
  std::uint64_t order_ = 0, sent_ = 0, delivered_ = 0, dropped_ = 0, muted_count_ = 0;
  std::vector<bool> muted_;
  std::mt19937_64 rng_;
  Vec3List positions_;
  std::vector<std::deque<Pending>> queues_;  ///< per receiver, ordered by due time
  std::vector<std::unique_ptr<comm::Transport>> endpoints_;
};

}  // namespace vcore::sim
