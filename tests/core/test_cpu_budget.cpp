// vcore::CpuBudget: expires on the calling thread's CPU time (not on time
// it spent waiting), soon after the budget is spent, never before.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "vcore/core/cpu_budget.hpp"

using namespace vcore;

namespace {
// Spins until `b` expires (or 5 s of wall time pass); returns the thread
// CPU time spent [ms].
double spin_until_expired(const CpuBudget& b) {
  const double c0 = thread_cpu_ms(), w0 = steady_ms();
  volatile double x = 1.0;
  while (!b.expired() && steady_ms() - w0 < 5000.0)
    for (int k = 0; k < 200; ++k) x = std::sqrt(x + 1.0);
  return thread_cpu_ms() - c0;
}
}  // namespace

TEST(CpuBudget, NoLimitNeverExpires) {
  const CpuBudget none;
  const CpuBudget nan(std::numeric_limits<double>::quiet_NaN());
  const CpuBudget inf(std::numeric_limits<double>::infinity());
  const double w0 = steady_ms();
  volatile double x = 1.0;
  while (steady_ms() - w0 < 5.0) x = std::sqrt(x + 1.0);
  EXPECT_FALSE(none.expired());
  EXPECT_FALSE(nan.expired());
  EXPECT_FALSE(inf.expired());
  EXPECT_EQ(none.elapsed_cpu_ms(), 0.0);
}

TEST(CpuBudget, ExpiresOnceTheBudgetIsSpentAndNotBefore) {
  for (double budget : {2.0, 10.0, 40.0}) {
    const CpuBudget b(budget);
    const double spent = spin_until_expired(b);
    ASSERT_TRUE(b.expired()) << budget << " ms not expired after 5 s of spinning";
    EXPECT_GE(b.elapsed_cpu_ms(), budget);
    // Polled all the time, the budget is noticed soon after it ran out:
    // within the VM clocks' 1 ms disagreement and a generous margin for a
    // loaded machine (the bound only has to catch a budget polled too
    // rarely, which would overrun by a multiple).
    EXPECT_LE(spent, 1.5 * budget + 2.0) << budget << " ms";
    EXPECT_TRUE(b.expired()) << "stays expired";
  }
}

TEST(CpuBudget, TimeSpentWaitingIsNotCharged) {
  const CpuBudget b(10.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(40));
  EXPECT_FALSE(b.expired()) << "40 ms asleep spend no CPU time";
  EXPECT_LT(b.elapsed_cpu_ms(), 10.0);
  spin_until_expired(b);
  EXPECT_TRUE(b.expired());
}

TEST(CpuBudget, AWorkBudgetExpiresOnTheWorkChargedAndNotOnTime) {
  WorkMeter meter;
  meter.add(123.0);  // work before the budget starts is not its own
  const CpuBudget b(0.5, &meter, true);  // 500 units
  EXPECT_TRUE(b.counts_work());
  // Time alone (CPU spent, nothing charged) does not spend it.
  const double w0 = steady_ms();
  volatile double x = 1.0;
  while (steady_ms() - w0 < 5.0) x = std::sqrt(x + 1.0);
  EXPECT_FALSE(b.expired());
  b.charge(499.0);
  EXPECT_FALSE(b.expired());
  b.charge(1.0);
  EXPECT_TRUE(b.expired());
  EXPECT_DOUBLE_EQ(meter.units(), 623.0);
  EXPECT_GT(b.elapsed_cpu_ms(), 0.0) << "still reports CPU time";
}

TEST(CpuBudget, ACpuBudgetWithAMeterCountsWorkButExpiresOnCpuTime) {
  WorkMeter meter;
  const CpuBudget b(5.0, &meter, false);
  EXPECT_FALSE(b.counts_work());
  b.charge(1e9);
  EXPECT_FALSE(b.expired()) << "work does not spend a CPU-time budget";
  EXPECT_DOUBLE_EQ(meter.units(), 1e9);
  spin_until_expired(b);
  EXPECT_TRUE(b.expired());
  // Without a meter, charges go nowhere.
  const CpuBudget none(5.0);
  none.charge(1e9);
  EXPECT_FALSE(none.counts_work());
}
