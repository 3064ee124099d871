#include "vcore/core/cpu_budget.hpp"

#include <time.h>
#include <unistd.h>

#include <cmath>

namespace vcore {

double thread_cpu_ms() noexcept {
#if defined(_POSIX_THREAD_CPUTIME) && _POSIX_THREAD_CPUTIME >= 0
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0) return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
#endif
  return steady_ms();
}

double steady_ms() noexcept {
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

CpuBudget::CpuBudget(double budget_ms) noexcept
    : budget_ms_(std::isnan(budget_ms) ? std::numeric_limits<double>::infinity() : budget_ms) {
  if (std::isfinite(budget_ms_)) {
    cpu0_ms_ = thread_cpu_ms();
    wall0_ = std::chrono::steady_clock::now();
    next_read_ms_ = 0.5 * budget_ms_;
  }
}

CpuBudget::CpuBudget(double budget_ms, WorkMeter* meter, bool by_work) noexcept : CpuBudget(budget_ms) {
  meter_ = meter;
  by_work_ = meter != nullptr && by_work;
  if (meter_) units0_ = meter_->units();
}

bool CpuBudget::expired() const noexcept {
  if (expired_) return true;
  if (!std::isfinite(budget_ms_)) return false;
  if (by_work_) {
    expired_ = meter_->units() - units0_ >= 1000.0 * budget_ms_;
    return expired_;
  }
  // A thread's CPU time cannot outrun the wall clock, but on a virtual
  // machine the two clocks come from different sources and the CPU clock
  // was measured to jump by up to 1 ms at once: read it (a system call)
  // once half the budget has passed on the steady clock, and after each
  // read again only once half of what was then left has passed (the CPU
  // cannot have spent it sooner): a handful of reads per budget, not one
  // per poll.
  const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0_).count();
  if (wall < next_read_ms_) return false;
  const double left = budget_ms_ - (thread_cpu_ms() - cpu0_ms_);
  expired_ = left <= 0.0;
  next_read_ms_ = left > kReadEveryPollMs ? wall + 0.5 * left : wall;
  return expired_;
}

double CpuBudget::elapsed_cpu_ms() const noexcept {
  if (!std::isfinite(budget_ms_)) return 0.0;
  return thread_cpu_ms() - cpu0_ms_;
}

}  // namespace vcore
