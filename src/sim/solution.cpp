/// @file solution.cpp
#include "vcore/sim/solution.hpp"

#include <algorithm>

#include "vcore/core/error.hpp"

namespace vcore::sim {

SolutionStep SolutionStep::of(double time, const agent::Agent& agent, const agent::StepResult& r) {
  SolutionStep s;
  s.time = time;
  s.drone = agent.id();
  s.large_obstacle_declared = r.large_obstacle_declared;
  s.core_replanned = r.core_replanned;
  s.replanned_on_new_core = r.replanned_on_new_core;
  s.core_version = agent.core_version();
  s.core_issuer = agent.core_issuer();
  s.search_ms = r.timings.search_ms;
  s.alas_ms = r.timings.alas_ms;
  s.plan_ms = r.timings.plan_ms;
  s.search_wall_ms = r.timings.search_wall_ms;
  s.alas_wall_ms = r.timings.alas_wall_ms;
  s.plan_wall_ms = r.timings.plan_wall_ms;
  for (const auto& m : r.outbox)
    if (const auto* a = std::get_if<comm::ActivationMsg>(&m)) s.activations_to.push_back(a->receiver);
  return s;
}

SolutionTracker::SolutionTracker(int num_drones) : n_(num_drones) {
  if (num_drones < 1) throw ConfigError("SolutionTracker.num_drones", "must be >= 1");
}

void SolutionTracker::Channel::reset(int n) {
  chain = 0.0;
  const auto m = static_cast<std::size_t>(n);
  acc.assign(m, 0.0);
  pending.assign(m, 0.0);
  alas.assign(m, 0.0);
  final.assign(m, 0.0);
}

// Critical path: a drone's chain work starts after the work of whoever
// activated it (pending), and its activations carry its total on.
void SolutionTracker::Channel::work(std::size_t i, double search_ms, double alas_ms, const std::vector<DroneId>& to,
                                    int n) {
  const double c = std::max(0.0, search_ms - alas_ms);
  if (c > 0.0) acc[i] = std::max(acc[i], pending[i]) + c;
  for (const DroneId j : to)
    if (j >= 0 && j < n) pending[static_cast<std::size_t>(j)] = std::max(pending[static_cast<std::size_t>(j)], acc[i]);
  if (alas_ms > 0.0) alas[i] = alas_ms;
}

void SolutionTracker::add(const SolutionStep& s) {
  if (s.drone < 0 || s.drone >= n_) return;
  const auto i = static_cast<std::size_t>(s.drone);
  if (s.large_obstacle_declared && !open_) {
    open_ = true;
    have_version_ = false;
    declared_at_ = s.time;
    cpu_.reset(n_);
    wall_.reset(n_);
    done_.assign(static_cast<std::size_t>(n_), 0);
  }
  if (!open_) return;
  cpu_.work(i, s.search_ms, s.alas_ms, s.activations_to, n_);
  wall_.work(i, s.search_wall_ms, s.alas_wall_ms, s.activations_to, n_);
  const bool newer = !have_version_ || s.core_version > version_ ||
                     (s.core_version == version_ && s.core_issuer > issuer_);
  if (s.core_replanned && newer) {  // a losing core (same search, other end) changes nothing
    version_ = s.core_version;
    issuer_ = s.core_issuer;
    have_version_ = true;
    cpu_.chain = cpu_.acc[i];
    wall_.chain = wall_.acc[i];
    std::fill(done_.begin(), done_.end(), 0);
  }
  const bool on_latest = s.core_version > version_ || (s.core_version == version_ && s.core_issuer >= issuer_);
  if (have_version_ && s.replanned_on_new_core && on_latest && !done_[i]) {
    done_[i] = 1;
    cpu_.final[i] = cpu_.alas[i] + s.plan_ms;
    wall_.final[i] = wall_.alas[i] + s.plan_wall_ms;
    if (std::all_of(done_.begin(), done_.end(), [](char d) { return d != 0; })) {
      for (Channel* c : {&cpu_, &wall_}) {
        c->solutions.push_back(c->chain + *std::max_element(c->final.begin(), c->final.end()));
        c->chains.push_back(c->chain);
      }
      latency_s_ += s.time - declared_at_;
      open_ = false;
    }
  }
}

}  // namespace vcore::sim
