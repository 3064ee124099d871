#pragma once
/// @file worker_pool.hpp
/// Private to vcore::sim: a fixed set of worker threads that run one
/// index-parallel loop at a time (Simulation's sense and plan phases).
/// for_each(n, f) calls f(i) exactly once for every i in [0, n) and returns
/// when all calls have returned; which thread runs which i is not
/// specified, so f must write only to slot i of its outputs. With one
/// thread (or n <= 1) everything runs on the caller, in index order.
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace vcore::sim::detail {

class WorkerPool {
 public:
  /// `threads` >= 1 threads take part, the caller included (threads - 1 are started).
  explicit WorkerPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work(); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const noexcept { return static_cast<int>(workers_.size()) + 1; }

  /// f(i) for every i in [0, n); f must not throw (catch inside and record per index).
  void for_each(int n, const std::function<void(int)>& f) {
    if (workers_.empty() || n <= 1) {
      for (int i = 0; i < n; ++i) f(i);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &f;
      n_ = n;
      next_ = 0;
      busy_ = static_cast<int>(workers_.size());
      ++generation_;
    }
    wake_.notify_all();
    run_items();
    std::unique_lock<std::mutex> lock(mutex_);
    idle_.wait(lock, [this] { return busy_ == 0; });
    job_ = nullptr;
  }

 private:
  /// Take indices until none is left (shared by the caller and the workers).
  void run_items() {
    for (;;) {
      int i;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (next_ >= n_) return;
        i = next_++;
      }
      (*job_)(i);
    }
  }

  void work() {
    unsigned long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_) return;
        seen = generation_;
      }
      run_items();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --busy_;
      }
      idle_.notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  const std::function<void(int)>* job_ = nullptr;
  int n_ = 0, next_ = 0, busy_ = 0;
  unsigned long generation_ = 0;
  bool quit_ = false;
};

}  // namespace vcore::sim::detail
