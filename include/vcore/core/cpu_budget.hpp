#pragma once
/// @file cpu_budget.hpp
/// A CPU-time budget of the calling thread (POSIX CLOCK_THREAD_CPUTIME_ID
/// where it exists, a steady clock elsewhere), cheap to poll: expired()
/// reads the (system-call) CPU clock only once half the budget has passed
/// on the steady clock, and after each read once half of the budget then
/// left has passed (a thread's CPU time cannot outrun the wall clock; the
/// half leaves room for a virtual machine's clocks, which disagree by up to
/// about 1 ms): about log2(budget / 0.02 ms) reads per budget. On a loaded
/// computer a preempted computation is therefore not charged the other
/// processes' time. Or a budget of work (WorkMeter), counted by the
/// computation polling it: its result then depends on its inputs alone.
#include <chrono>
#include <limits>

namespace vcore {

/// Milliseconds of CPU time of the calling thread (arbitrary origin).
double thread_cpu_ms() noexcept;
/// Milliseconds on the steady (wall) clock (arbitrary origin).
double steady_ms() noexcept;

/// CPU time of the calling thread and wall time since construction, for
/// figures reported both ways (a loaded computer inflates the wall time of
/// a computation, not its CPU time).
class Stopwatch {
 public:
  Stopwatch() noexcept : cpu0_(thread_cpu_ms()), wall0_(steady_ms()) {}
  double cpu_ms() const noexcept { return thread_cpu_ms() - cpu0_; }
  double wall_ms() const noexcept { return steady_ms() - wall0_; }

 private:
  double cpu0_, wall0_;
};

/// Work a computation has done, counted by the computation itself (the
/// optimizer's cost evaluations, A* expansions and cell readings, the final
/// check's samples), in
/// work units: one unit is about one microsecond of CPU time on the machine
/// the charges were calibrated on (docs/performance.md, "Work budgets").
/// A budget of work instead of CPU time makes a computation's result
/// depend on its inputs alone, not on the machine's speed or load.
class WorkMeter {
 public:
  void add(double units) noexcept { units_ += units; }
  double units() const noexcept { return units_; }

 private:
  double units_ = 0.0;
};

class CpuBudget {
 public:
  /// No limit: never expires.
  CpuBudget() noexcept = default;
  /// `budget_ms` of the calling thread's CPU time, starting now; +inf = no limit.
  explicit CpuBudget(double budget_ms) noexcept;
  /// With a meter, every charge() is counted on it; with `by_work` the
  /// budget is `budget_ms` of work (1000 units per ms) counted from now on,
  /// expired() once the computations polling it charged that much, else
  /// CPU time as above. nullptr meter: the CPU-time budget above.
  /// elapsed_cpu_ms() reports CPU time either way.
  CpuBudget(double budget_ms, WorkMeter* meter, bool by_work) noexcept;

  /// Count work done under this budget (onto its meter; nothing for a
  /// CPU-time budget). Computations that poll a budget charge it.
  void charge(double units) const noexcept {
    if (meter_) meter_->add(units);
  }
  /// The budget is one of work, not of CPU time.
  bool counts_work() const noexcept { return by_work_; }

  /// True once the calling thread spent the budget since construction.
  /// Must be polled from the thread that constructed it.
  bool expired() const noexcept;
  /// CPU time spent since construction [ms] (one system call).
  double elapsed_cpu_ms() const noexcept;
  double budget_ms() const noexcept { return budget_ms_; }

 private:
  double budget_ms_ = std::numeric_limits<double>::infinity();
  double cpu0_ms_ = 0.0;
  std::chrono::steady_clock::time_point wall0_{};
  static constexpr double kReadEveryPollMs = 0.02;  ///< below this much left, every poll reads
  mutable double next_read_ms_ = 0.0;  ///< steady-clock time since construction of the next CPU read [ms]
  mutable bool expired_ = false;
  WorkMeter* meter_ = nullptr;
  double units0_ = 0.0;
  bool by_work_ = false;
};

}  // namespace vcore
