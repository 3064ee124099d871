// Seed corpus of fuzz_codec: real encoded messages (scripts/fuzz.sh).
//
//   gen_codec_seeds OUT_DIR
//
// Flies a 4-drone virtual-core swarm for a few simulated seconds in an
// empty, fully known voxel grid (perfect tracking, every message delivered
// to every drone on the next step), and writes every outbox message,
// encoded with comm::encode, to OUT_DIR: one file per distinct frame, named
// after its kind and a hash of its bytes. Adds hand-built activation,
// boundary-resolved and state messages (an open sky produces none).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/comm/codec.hpp"
#include "vcore/map/voxel_grid.hpp"

namespace {

using namespace vcore;

/// FNV-1a, 64 bit: a stable file name for a frame.
std::uint64_t fnv1a(const std::vector<std::uint8_t>& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::uint8_t b : bytes) {
    h ^= b;
    h *= 1099511628211ull;
  }
  return h;
}

class CorpusWriter {
 public:
  explicit CorpusWriter(std::filesystem::path dir) : dir_(std::move(dir)) {}
  void add(const comm::Message& m) {
    const std::vector<std::uint8_t> bytes = comm::encode(m);
    char name[64];
    std::snprintf(name, sizeof name, "%s-%016llx", comm::kind_of(m), static_cast<unsigned long long>(fnv1a(bytes)));
    ++seen_[comm::kind_of(m)];
    if (!written_.emplace(name, bytes.size()).second) return;  // same frame again
    std::ofstream out(dir_ / name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + (dir_ / name).string());
  }
  void report() const {
    for (const auto& [kind, n] : seen_) std::printf("gen_codec_seeds: %s messages: %d\n", kind.c_str(), n);
    std::printf("gen_codec_seeds: %zu distinct frames in %s\n", written_.size(), dir_.string().c_str());
  }

 private:
  std::filesystem::path dir_;
  std::map<std::string, int> seen_;
  std::map<std::string, std::size_t> written_;
};

void fly_swarm(CorpusWriter& corpus) {
  const int n = 4;
  map::VoxelGridConfig g;
  g.bounds = Box3(Vec3(-4, -6, 0), Vec3(18, 6, 3));
  g.resolution = 0.1;
  g.inflation = 0.3;
  map::VoxelGrid map(g);
  map.fill(map::CellState::kFree);

  agent::AgentConfig c;
  c.mode = agent::FormationMode::kVirtualCore;
  c.num_drones = n;
  for (int i = 0; i < n; ++i) {
    const Vec3 start(1.5 * (i % 2), 1.5 * (i / 2) - 0.75, 1.0);  // a 1.5 m square
    c.starts.push_back(start);
    c.goals.push_back(start + Vec3(12, 0, 0));
  }
  std::vector<agent::Agent> agents;
  for (int i = 0; i < n; ++i) agents.emplace_back(c, i, map);

  std::vector<State> state(n);
  for (int i = 0; i < n; ++i) state[i].position = c.starts[i];
  std::vector<std::optional<spline::UniformBSpline>> flying(n);
  std::vector<comm::Message> wire;
  const double dt = 0.05;
  for (double t = 0; t < 6.0; t += dt) {
    std::vector<comm::Message> sent;
    for (int i = 0; i < n; ++i) {
      for (const comm::Message& m : wire) agents[i].on_message(m, t);
      agents[i].on_odometry(state[i], t);
      agent::StepResult r = agents[i].step(t);
      if (r.trajectory) flying[i] = std::move(r.trajectory);
      for (comm::Message& m : r.outbox) {
        corpus.add(m);
        sent.push_back(std::move(m));
      }
    }
    wire = std::move(sent);
    for (int i = 0; i < n; ++i) {
      if (!flying[i]) continue;
      const double te = std::min(t + dt, flying[i]->end_time());
      state[i].position = flying[i]->position(te);
      state[i].velocity = flying[i]->velocity(te);
      state[i].acceleration = flying[i]->acceleration(te);
    }
  }
}

void hand_built(CorpusWriter& corpus) {
  comm::ActivationMsg a;
  a.sender = 1;
  a.receiver = 2;
  a.initiator = 1;
  a.initiation_time = 12.5;
  a.collision_point = Vec3(6.0, 0.2, 1.0);
  a.endpoint1 = Vec3(6.0, -3.0, 1.0);
  a.endpoint2 = Vec3(6.0, 3.5, 1.0);
  a.search_direction = Vec3(0, 1, 0);
  a.hops = 1;
  corpus.add(a);

  comm::BoundaryResolvedMsg b;
  b.sender = 2;
  b.initiator = 1;
  b.initiation_time = 12.5;
  b.collision_point = Vec3(6.0, 0.2, 1.0);
  b.boundary_point = Vec3(6.0, 4.1, 1.0);
  b.core_guide_point = Vec3(6.0, 5.0, 1.0);
  b.core_version = 3;
  b.resolution_time = 12.9;
  corpus.add(b);

  comm::StateMsg s;
  s.sender = 3;
  s.time = 7.25;
  s.state.position = Vec3(2.0, -0.5, 1.2);
  s.state.velocity = Vec3(1.1, 0.1, 0.0);
  s.state.acceleration = Vec3(0.3, -0.2, 0.05);
  s.status = static_cast<std::uint8_t>(agent::AgentStatus::kPlanned);
  corpus.add(s);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: gen_codec_seeds OUT_DIR\n");
    return 2;
  }
  try {
    const std::filesystem::path dir(argv[1]);
    std::filesystem::create_directories(dir);
    CorpusWriter corpus(dir);
    fly_swarm(corpus);
    hand_built(corpus);
    corpus.report();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gen_codec_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
