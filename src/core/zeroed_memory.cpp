#include "vcore/core/zeroed_memory.hpp"

#include <cstdlib>
#include <cstring>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vcore::memory {

namespace {
#if defined(__linux__)
constexpr std::size_t kMapFrom = std::size_t(1) << 17;  // 128 KiB, glibc's initial mmap threshold
#endif
}  // namespace

void* zeroed_alloc(std::size_t bytes, bool resident) noexcept {
  if (bytes == 0) return nullptr;
#if defined(__linux__)
  if (bytes >= kMapFrom) {
    const int flags = MAP_PRIVATE | MAP_ANONYMOUS | (resident ? MAP_POPULATE : 0);
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, flags, -1, 0);
    return p == MAP_FAILED ? nullptr : p;
  }
#endif
  void* p = std::calloc(bytes, 1);
  if (p != nullptr && resident) std::memset(p, 0, bytes);  // calloc may have left fresh pages unmapped
  return p;
}

void zeroed_free(void* p, std::size_t bytes) noexcept {
  if (p == nullptr) return;
#if defined(__linux__)
  if (bytes >= kMapFrom) {
    munmap(p, bytes);
    return;
  }
#endif
  (void)bytes;
  std::free(p);
}

}  // namespace vcore::memory
