#pragma once
/// @file transport.hpp
/// The transport interface integrators implement (radio, DDS, in-process
/// bus). The planner never calls it itself: the shell takes the agent's
/// outbox and publishes it, and hands what arrives to Agent::on_message.
#include <vector>

#include "vcore/comm/messages.hpp"

namespace vcore::comm {

class Transport {
 public:
  virtual ~Transport() = default;
  /// Send to every drone (or to receiver_of(msg) when addressed).
  virtual void publish(const Message& msg) = 0;
  /// Append every message that has arrived since the last call, in arrival
  /// order, to `out`. Returns how many were appended. Never blocks.
  virtual std::size_t receive(std::vector<Message>& out) = 0;
};

}  // namespace vcore::comm
