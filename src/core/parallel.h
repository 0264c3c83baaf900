// Internal: wall-clock timing and a static parallel loop, shared by the solvers.
#ifndef SHELLSPACE_SRC_PARALLEL_H_
#define SHELLSPACE_SRC_PARALLEL_H_

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <string>
#include <vector>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

using Clock = std::chrono::steady_clock;

inline double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Runs fn(t) for t = 0 .. threads - 1, each on its own thread (t = 0 on the caller's).
template <typename Fn>
void RunOnThreads(int threads, const Fn& fn) {
  std::vector<std::thread> pool;
  pool.reserve(std::max(0, threads - 1));
  for (int t = 1; t < threads; ++t) pool.emplace_back([&fn, t] { fn(t); });
  fn(0);
  for (std::thread& thread : pool) thread.join();
}

// Runs fn(i) for i = 0 .. n - 1, dealt round-robin to min(num_threads, n) threads (for a
// few large independent tasks, such as the blocks of a block-diagonal matrix).
template <typename Fn>
void ForEachOnThreads(int num_threads, int n, const Fn& fn) {
  const int threads = std::max(1, std::min(num_threads, n));
  RunOnThreads(threads, [&](int t) {
    for (int i = t; i < n; i += threads) fn(i);
  });
}

// Runs task(i, worker) for i = 0 .. n - 1 on `workers` threads (worker in [0, workers):
// a worker's state, e.g. a solver structure, serves every task it runs), each worker
// taking the next task as it becomes free (tasks of unequal cost, such as geodesic
// solves, keep every worker busy). Once a task has thrown, or stop() (called before
// each task, from the workers) returns true, no further task starts; the running ones
// finish. The first exception is rethrown once they have; otherwise returns false
// where stop() ended the loop early, true where every task ran.
template <typename Task, typename Stop>
bool ForEachConcurrently(int workers, int n, const Task& task, const Stop& stop) {
  std::exception_ptr failure;
  std::mutex mutex;
  std::atomic<int> next{0};
  std::atomic<bool> halt{false};
  RunOnThreads(workers, [&](int worker) {
    for (int i; !halt && (i = next++) < n;) {
      if (stop()) {
        halt = true;
        break;
      }
      try {
        task(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        halt = true;
      }
    }
  });
  if (failure) std::rethrow_exception(failure);
  return !halt;
}

template <typename Task>
void ForEachConcurrently(int workers, int n, const Task& task) {
  ForEachConcurrently(workers, n, task, [] { return false; });
}

// A solve's per-iteration progress hook that throws Cancelled(message) once `cancelled`
// returns true (nullptr where `cancelled` is empty: the solve stays silent).
inline std::function<void(const std::string&)> CancellationHook(const std::function<bool()>& cancelled,
                                                                const std::string& message) {
  if (!cancelled) return nullptr;
  return [cancelled, message](const std::string&) {
    if (cancelled()) throw Cancelled(message);
  };
}

// Runs fn(thread, begin, end) over [0, n) split into contiguous chunks, one per thread
// (the calling thread takes the first); fewer threads where chunks would be tiny.
template <typename Fn>
void ParallelFor(int num_threads, int n, const Fn& fn) {
  constexpr int kMinPerThread = 128;
  const int threads = std::max(1, std::min(num_threads, n / kMinPerThread));
  if (threads == 1) {
    fn(0, 0, n);
    return;
  }
  auto begin = [n, threads](int t) { return static_cast<int>(static_cast<long long>(n) * t / threads); };
  RunOnThreads(threads, [&](int t) { fn(t, begin(t), begin(t + 1)); });
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_PARALLEL_H_
