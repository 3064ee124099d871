#pragma once
// Thread CPU time for compute budgets and timings (private to the library).
// POSIX CLOCK_THREAD_CPUTIME_ID where it exists, a steady clock elsewhere:
// on a shared or loaded computer a preempted computation must not be
// charged the other processes' time.
#include <time.h>
#include <unistd.h>

#include <chrono>

namespace vcore::detail {

/// Milliseconds of CPU time of the calling thread (arbitrary origin).
inline double thread_cpu_ms() noexcept {
#if defined(_POSIX_THREAD_CPUTIME) && _POSIX_THREAD_CPUTIME >= 0
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0) return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
#endif
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace vcore::detail
