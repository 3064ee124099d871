#include "vcore/comm/messages.hpp"

namespace vcore::comm {

DroneId sender_of(const Message& m) noexcept {
  return std::visit([](const auto& x) { return x.sender; }, m);
}

DroneId receiver_of(const Message& m) noexcept {
  if (const auto* a = std::get_if<ActivationMsg>(&m)) return a->receiver;
  if (const auto* c = std::get_if<CoreTrajectoryMsg>(&m)) return c->receiver;
  return kBroadcast;
}

const char* kind_of(const Message& m) noexcept {
  switch (m.index()) {
    case 0: return "trajectory";
    case 1: return "core";
    case 2: return "activation";
    case 3: return "resolved";
    case 4: return "state";
  }
  return "?";
}

}  // namespace vcore::comm
