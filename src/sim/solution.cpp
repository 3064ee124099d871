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
  for (const auto& m : r.outbox)
    if (const auto* a = std::get_if<comm::ActivationMsg>(&m)) s.activations_to.push_back(a->receiver);
  return s;
}

SolutionTracker::SolutionTracker(int num_drones) : n_(num_drones) {
  if (num_drones < 1) throw ConfigError("SolutionTracker.num_drones", "must be >= 1");
}

void SolutionTracker::add(const SolutionStep& s) {
  if (s.drone < 0 || s.drone >= n_) return;
  const auto i = static_cast<std::size_t>(s.drone);
  if (s.large_obstacle_declared && !open_) {
    open_ = true;
    have_version_ = false;
    declared_at_ = s.time;
    chain_ = 0.0;
    acc_.assign(static_cast<std::size_t>(n_), 0.0);
    pending_.assign(static_cast<std::size_t>(n_), 0.0);
    alas_.assign(static_cast<std::size_t>(n_), 0.0);
    final_.assign(static_cast<std::size_t>(n_), 0.0);
    done_.assign(static_cast<std::size_t>(n_), 0);
  }
  if (!open_) return;
  // Critical path: a drone's chain work starts after the work of whoever
  // activated it (pending_), and its activations carry its total on.
  const double c = std::max(0.0, s.search_ms - s.alas_ms);
  if (c > 0.0) acc_[i] = std::max(acc_[i], pending_[i]) + c;
  for (const DroneId j : s.activations_to)
    if (j >= 0 && j < n_) pending_[static_cast<std::size_t>(j)] = std::max(pending_[static_cast<std::size_t>(j)], acc_[i]);
  if (s.alas_ms > 0.0) alas_[i] = s.alas_ms;
  const bool newer = !have_version_ || s.core_version > version_ ||
                     (s.core_version == version_ && s.core_issuer > issuer_);
  if (s.core_replanned && newer) {  // a losing core (same search, other end) changes nothing
    version_ = s.core_version;
    issuer_ = s.core_issuer;
    have_version_ = true;
    chain_ = acc_[i];
    std::fill(done_.begin(), done_.end(), 0);
  }
  const bool on_latest = s.core_version > version_ || (s.core_version == version_ && s.core_issuer >= issuer_);
  if (have_version_ && s.replanned_on_new_core && on_latest && !done_[i]) {
    done_[i] = 1;
    final_[i] = alas_[i] + s.plan_ms;
    if (std::all_of(done_.begin(), done_.end(), [](char d) { return d != 0; })) {
      solution_ms_.push_back(chain_ + *std::max_element(final_.begin(), final_.end()));
      chain_ms_.push_back(chain_);
      latency_s_ += s.time - declared_at_;
      open_ = false;
    }
  }
}

}  // namespace vcore::sim
