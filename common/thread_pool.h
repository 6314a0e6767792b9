// ThreadPool: a fixed set of worker threads for fork-join loops, e.g. the agents of one update.
//
// ParallelFor(n, fn) runs fn(0) .. fn(n-1) across the workers and the calling thread and returns when
// all have finished. Iterations must be independent; which thread runs which index is unspecified, so
// results must not depend on it (the learning core gives every agent its own workspace and RNG stream).
//
// Thread safety: ParallelFor may be called from one thread at a time.
#pragma once

#include <algorithm>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rqf {

// The update threads a learner uses unless told otherwise: one per hardware thread (at most 64), so that the
// update runs on every core the actors leave idle between their short env steps. Measured on the 2-core
// machine (docs/BENCHMARKS.md, rqf-bench-run): 2 threads beat 1 for a whole run although the actors share
// the cores.
inline int DefaultUpdateThreads() {
  return int(std::min(64u, std::max(1u, std::thread::hardware_concurrency())));
}

class ThreadPool {
 public:
  // num_threads counts the calling thread: 1 runs everything inline. 0 means one per hardware thread.
  explicit ThreadPool(int num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  void ParallelFor(int n, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  void RunAvailable();

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable work_cv_;
  std::condition_variable done_cv_;
  const std::function<void(int)>* fn_ = nullptr;  // guarded by mu_
  int next_ = 0;                                   // guarded by mu_
  int end_ = 0;                                    // guarded by mu_
  int unfinished_ = 0;                             // guarded by mu_
  long long generation_ = 0;                       // guarded by mu_
  bool stop_ = false;                              // guarded by mu_
};

}  // namespace rqf
