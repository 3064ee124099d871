#pragma once
/// @file zeroed_memory.hpp
/// Zero-filled memory for large, sparsely used buffers (map cells, search
/// nodes): pages are mapped on first touch, so parts never touched cost
/// neither time nor memory, and freed blocks go back to the system. On
/// Linux, blocks of 128 KiB and more come from mmap directly: from calloc
/// they would, once glibc's mmap threshold has risen past their size
/// (it rises when such a block is freed), come from the heap and be
/// zeroed, and so made resident, in full (a 64-drone run held 2 GB after
/// ten trials that each touched 0.34 GB). Internal to vcore.
#include <cstddef>

namespace vcore::memory {

/// `bytes` zero bytes (nullptr for 0 bytes or when out of memory). With
/// `resident`, every page is mapped now (mmap's MAP_POPULATE; elsewhere
/// written once): for buffers used inside a CPU-time budget, whose first
/// touches would otherwise spend the budget on page faults.
void* zeroed_alloc(std::size_t bytes, bool resident = false) noexcept;
/// Release a block from zeroed_alloc of the same `bytes` (nullptr: nothing).
void zeroed_free(void* p, std::size_t bytes) noexcept;

}  // namespace vcore::memory
