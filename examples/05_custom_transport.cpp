// Example 05: the integrator's own radio. vcore::comm::Transport is two
// calls, publish() and receive(); the agent never calls them itself: the
// shell publishes r.outbox and hands what arrived to on_message(). This
// radio is a lossy in-memory link that carries the real wire format (the
// vcore::comm codec) with 60 ms latency and 20 % loss per receiver, and
// three drones fly a formation over it. The agent's re-sends (docs/
// integration.md, "Delivery") make up for what the link loses.
#include <cstdio>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/comm/codec.hpp"
#include "vcore/comm/transport.hpp"
#include "vcore/map/voxel_grid.hpp"

using namespace vcore;

/// The shared medium: frames in flight to each receiver, with their arrival time.
struct Air {
  struct Frame {
    double due;
    std::vector<std::uint8_t> bytes;
  };
  double now = 0.0, latency = 0.06, loss = 0.2;
  std::mt19937_64 rng{42};
  std::vector<std::deque<Frame>> in_flight;
  std::uint64_t sent = 0, lost = 0, refused = 0;
};

class LossyRadio final : public comm::Transport {
 public:
  LossyRadio(Air& air, DroneId id, int num_drones) : air_(air), id_(id) { limits_.num_drones = num_drones; }

  void publish(const comm::Message& msg) override {
    const std::vector<std::uint8_t> frame = comm::encode(msg);  // what goes over the air
    const DroneId to = comm::receiver_of(msg);                  // kBroadcast or one drone
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int r = 0; r < static_cast<int>(air_.in_flight.size()); ++r) {
      if (r == id_ || (to != comm::kBroadcast && to != r)) continue;
      ++air_.sent;
      if (u(air_.rng) < air_.loss) {
        ++air_.lost;
        continue;
      }
      air_.in_flight[r].push_back({air_.now + air_.latency, frame});
    }
  }

  std::size_t receive(std::vector<comm::Message>& out) override {
    std::size_t n = 0;
    auto& q = air_.in_flight[id_];
    while (!q.empty() && q.front().due <= air_.now) {
      comm::Message msg;
      if (comm::decode(q.front().bytes, limits_, msg).status == comm::DecodeStatus::kOk) {
        out.push_back(std::move(msg));
        ++n;
      } else {
        ++air_.refused;  // a corrupt or foreign frame never reaches the agent
      }
      q.pop_front();
    }
    return n;
  }

 private:
  Air& air_;
  DroneId id_;
  comm::ValidationLimits limits_;
};

int main() {
  const int n = 3;
  const Vec3List starts = {Vec3(0, 0, 1), Vec3(-1.5, -1.5, 1), Vec3(-1.5, 1.5, 1)};  // a triangle
  Vec3List goals;
  for (const Vec3& s : starts) goals.push_back(s + Vec3(12, 0, 0));

  map::VoxelGridConfig gc;  // open space, known free (the radio is the point here)
  gc.bounds = Box3(Vec3(-4, -6, 0), Vec3(14, 6, 3));
  gc.inflation = 0.3;
  map::VoxelGrid map(gc);
  map.fill(map::CellState::kFree);

  agent::AgentConfig cfg;
  cfg.num_drones = n;
  cfg.starts = starts;
  cfg.goals = goals;
  cfg.core.speed = 1.0;
  std::vector<agent::Agent> agents;
  Air air;
  air.in_flight.resize(n);
  std::vector<LossyRadio> radios;
  for (int i = 0; i < n; ++i) {
    agents.emplace_back(cfg, i, map);  // one map shared read-only: all know the same
    radios.emplace_back(air, i, n);
  }

  std::vector<State> state(n);
  std::vector<std::optional<spline::UniformBSpline>> traj(n);
  for (int i = 0; i < n; ++i) state[i].position = starts[i];
  std::vector<comm::Message> inbox;
  const double dt = 0.01;
  double t = 0.0, worst_gap = 1e9;
  bool all_home = false;
  for (; t < 40.0 && !all_home; t += dt) {
    air.now = t;
    all_home = true;
    for (int i = 0; i < n; ++i) {
      inbox.clear();
      radios[i].receive(inbox);
      for (const auto& m : inbox) agents[i].on_message(m, t);
      agents[i].on_odometry(state[i], t);
      agent::StepResult r = agents[i].step(t);
      if (r.trajectory) traj[i] = std::move(r.trajectory);
      for (const auto& m : r.outbox) radios[i].publish(m);
    }
    for (int i = 0; i < n; ++i) {
      if (traj[i]) {
        const double te = std::min(t + dt, traj[i]->end_time());
        state[i] = State{traj[i]->position(te), te < traj[i]->end_time() ? traj[i]->velocity(te) : Vec3::Zero(),
                         Vec3::Zero()};
      }
      all_home = all_home && agents[i].arrived();
      for (int j = 0; j < i; ++j) worst_gap = std::min(worst_gap, (state[i].position - state[j].position).norm());
    }
  }
  std::uint64_t resends = 0;
  for (const auto& a : agents) resends += a.stats().trajectory_resends + a.stats().core_resends;
  std::printf("radio: %d drones home: %s after %.1f s; closest pair %.2f m; %llu frames sent, %llu lost, "
              "%llu refused; %llu re-sends by the agents\n",
              n, all_home ? "yes" : "no", t, worst_gap, static_cast<unsigned long long>(air.sent),
              static_cast<unsigned long long>(air.lost), static_cast<unsigned long long>(air.refused),
              static_cast<unsigned long long>(resends));
  // Every drone must have its core although one frame in five was lost.
  for (const auto& a : agents)
    if (a.core() == nullptr) return 1;
  return all_home && air.lost > 0 && worst_gap > 0.4 ? 0 : 1;
}
