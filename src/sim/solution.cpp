/// @file solution.cpp
#include "vcore/sim/solution.hpp"

#include <algorithm>

#include "vcore/core/error.hpp"

namespace vcore::sim {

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
    alas_.assign(static_cast<std::size_t>(n_), 0.0);
    final_.assign(static_cast<std::size_t>(n_), 0.0);
    done_.assign(static_cast<std::size_t>(n_), 0);
  }
  if (!open_) return;
  chain_ += std::max(0.0, s.search_ms - s.alas_ms);
  if (s.alas_ms > 0.0) alas_[i] = s.alas_ms;
  if (s.core_replanned) {
    version_ = s.core_version;
    issuer_ = s.core_issuer;
    have_version_ = true;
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
