// Parallel loops over oneTBB. Results never depend on the thread count: work is split into
// fixed chunks whose outputs are combined in chunk order.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>

namespace wg {

/// @brief Limits the TBB worker count while alive (0 = hardware concurrency).
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

/// @brief The threads parallel_for may use now: the innermost ThreadLimit's count, else the
/// machine's.
int thread_count();

/// @brief Calls `body(begin, end)` over [0, n) in chunks of `grain`, in parallel.
void parallel_for(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body);

/// @brief Calls `task(i)` for i in [0, n) on at most `workers` threads at once (each may run
/// parallel_for inside), for few large tasks whose number in flight bounds memory; the first
/// exception is rethrown once every running task has returned, and no task starts after it.
void parallel_tasks(size_t n, size_t workers, const std::function<void(size_t)>& task);

}  // namespace wg
