#include "vcore/sim/bus.hpp"

#include "vcore/core/error.hpp"

namespace vcore::sim {

class Bus::Endpoint final : public comm::Transport {
 public:
  Endpoint(Bus& bus, DroneId id) : bus_(bus), id_(id) {}
  void publish(const comm::Message& msg) override { bus_.publish_from(id_, msg); }
  std::size_t receive(std::vector<comm::Message>& out) override { return bus_.receive_for(id_, out); }

 private:
  Bus& bus_;
  DroneId id_;
};

Bus::Bus(int num_drones, const BusConfig& c) : config_(c), rng_(c.seed) {
  require(num_drones >= 1, "BusConfig.num_drones", num_drones, "must be >= 1");
  require(std::isfinite(c.latency_s) && c.latency_s >= 0, "BusConfig.latency_s", c.latency_s, "must be >= 0");
  require(c.drop_rate >= 0 && c.drop_rate <= 1, "BusConfig.drop_rate", c.drop_rate, "must be in [0, 1]");
  require(std::isfinite(c.range_m) && c.range_m >= 0, "BusConfig.range_m", c.range_m, "must be >= 0");
  positions_.assign(num_drones, Vec3::Zero());
  muted_.assign(static_cast<std::size_t>(num_drones), false);
  queues_.resize(num_drones);
  for (int i = 0; i < num_drones; ++i) endpoints_.push_back(std::make_unique<Endpoint>(*this, i));
}

void Bus::set_muted(DroneId id, bool m) {
  muted_.at(static_cast<std::size_t>(id)) = m;
  if (m) {
    muted_count_ += queues_.at(id).size();
    queues_.at(id).clear();
  }
}

void Bus::publish_from(DroneId from, const comm::Message& msg) {
  if (muted_[static_cast<std::size_t>(from)]) {
    ++muted_count_;
    return;
  }
  ++sent_;
  const DroneId to = comm::receiver_of(msg);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < static_cast<int>(queues_.size()); ++r) {
    if (r == from) continue;
    if (to != comm::kBroadcast && to != r) continue;
    // One draw per (message, receiver) whatever the outcome: the stream of
    // draws does not depend on the range or on earlier drops.
    const double draw = u(rng_);
    if (muted_[static_cast<std::size_t>(r)]) {
      ++muted_count_;
      continue;
    }
    if (config_.range_m > 0 && (positions_[r] - positions_[from]).norm() > config_.range_m) {
      ++dropped_;
      continue;
    }
    if (draw < config_.drop_rate) {
      ++dropped_;
      continue;
    }
    queues_[r].push_back(Pending{now_ + config_.latency_s, order_++, msg});
  }
}

std::size_t Bus::receive_for(DroneId to, std::vector<comm::Message>& out) {
  auto& q = queues_.at(to);
  std::size_t n = 0;
  // Constant latency keeps every queue sorted by due time.
  while (!q.empty() && q.front().due <= now_ + 1e-12) {
    out.push_back(std::move(q.front().msg));
    q.pop_front();
    ++n;
  }
  delivered_ += n;
  return n;
}

}  // namespace vcore::sim
