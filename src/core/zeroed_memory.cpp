#include "vcore/core/zeroed_memory.hpp"

#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vcore::memory {

namespace {
#if defined(__linux__)
constexpr std::size_t kMapFrom = std::size_t(1) << 17;  // 128 KiB, glibc's initial mmap threshold
#endif
}  // namespace

void* zeroed_alloc(std::size_t bytes) noexcept {
  if (bytes == 0) return nullptr;
#if defined(__linux__)
  if (bytes >= kMapFrom) {
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    return p == MAP_FAILED ? nullptr : p;
  }
#endif
  return std::calloc(bytes, 1);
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
