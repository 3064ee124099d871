#pragma once
// Test helper: this process's resident set, for tests of what memory the
// library keeps mapped (Linux /proc/self/statm; -1 elsewhere: skip).
#include <fstream>

namespace vcore_test {

inline long long resident_bytes() {
  std::ifstream f("/proc/self/statm");
  long long size = 0, pages = 0;
  if (!(f >> size >> pages)) return -1;
  return pages * 4096LL;
}

}  // namespace vcore_test
