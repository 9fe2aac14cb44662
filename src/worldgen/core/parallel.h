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

/// @brief Runs `fn` on this thread with every parallel_for inside it (and thread_count())
/// held to at most `threads` threads (≥ 1), whatever the global limit: for work that runs
/// beside another thread's, so that the two do not ask for more cores than there are.
void with_thread_limit(int threads, const std::function<void()>& fn);

/// @brief Calls `body(begin, end)` over [0, n) in chunks of `grain`, in parallel.
void parallel_for(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body);

/// @brief Calls `task(i)` for i in [0, n) on at most `workers` threads at once (each may run
/// parallel_for inside), for few large tasks whose number in flight bounds memory; the first
/// exception is rethrown once every running task has returned, and no task starts after it.
void parallel_tasks(size_t n, size_t workers, const std::function<void(size_t)>& task);

}  // namespace wg
