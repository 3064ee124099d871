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
#include <cstring>
#include <new>
#include <utility>

namespace vcore::memory {

/// `bytes` zero bytes (nullptr for 0 bytes or when out of memory). With
/// `resident`, every page is mapped now (mmap's MAP_POPULATE; elsewhere
/// written once): for buffers used inside a CPU-time budget, whose first
/// touches would otherwise spend the budget on page faults.
void* zeroed_alloc(std::size_t bytes, bool resident = false) noexcept;
/// Release a block from zeroed_alloc of the same `bytes` (nullptr: nothing).
void zeroed_free(void* p, std::size_t bytes) noexcept;

/// n zero-initialised values of a trivially copyable T from zeroed_alloc
/// (the cell storage of a VoxelGrid, the node buffer of an AStar).
/// Copyable; a copy is resident.
template <class T>
class ZeroedArray {
 public:
  ZeroedArray() = default;
  ZeroedArray(const ZeroedArray& o) {
    reset(o.n_);
    if (o.n_ > 0) std::memcpy(static_cast<void*>(p_), o.p_, o.n_ * sizeof(T));
  }
  ZeroedArray(ZeroedArray&& o) noexcept : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  ZeroedArray& operator=(ZeroedArray o) noexcept {
    std::swap(p_, o.p_);
    std::swap(n_, o.n_);
    return *this;
  }
  ~ZeroedArray() { zeroed_free(p_, n_ * sizeof(T)); }
  /// n values, all zero (fresh pages, resident at once with `resident`;
  /// the old contents are released first). Throws std::bad_alloc.
  void reset(std::size_t n, bool resident = false) {
    zeroed_free(p_, n_ * sizeof(T));
    p_ = nullptr;
    n_ = 0;
    if (n == 0) return;
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_alloc();
    p_ = static_cast<T*>(zeroed_alloc(n * sizeof(T), resident));
    if (p_ == nullptr) throw std::bad_alloc();
    n_ = n;
  }
  std::size_t size() const noexcept { return n_; }
  bool empty() const noexcept { return n_ == 0; }
  T* data() noexcept { return p_; }
  const T* data() const noexcept { return p_; }
  T& operator[](std::size_t i) noexcept { return p_[i]; }
  const T& operator[](std::size_t i) const noexcept { return p_[i]; }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace vcore::memory
