// Parallel loops (core/parallel.h): a thread limit held by one thread bounds that thread's loops
// and thread_count(), and is gone again after it; the chunks cover the range once whatever the
// limit, so a loop's result does not depend on it.
#include <worldgen/core/parallel.h>

#include <atomic>
#include <stdexcept>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace wg {
namespace {

// the distinct threads a loop of many slow-ish chunks ran on, and that it covered [0, n) once
std::set<std::thread::id> loop_threads(size_t n) {
  std::mutex m;
  std::set<std::thread::id> ids;
  std::vector<std::atomic<int>> hits(n);
  parallel_for(n, 1, [&](size_t a, size_t b) {
    volatile double x = 0.0;
    for (int r = 0; r < 200000; ++r) x = x + 1.0;  // long enough for a second thread to take a chunk
    for (size_t i = a; i < b; ++i) ++hits[i];
    std::lock_guard lock(m);
    ids.insert(std::this_thread::get_id());
  });
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << i;
  return ids;
}

TEST(Parallel, AThreadLimitHoldsThisThreadsLoopsToItsCount) {
  ThreadLimit two(2);
  ASSERT_EQ(thread_count(), 2);
  int inside = 0;
  size_t threads_inside = 0;
  with_thread_limit(1, [&] {
    inside = thread_count();
    threads_inside = loop_threads(64).size();
  });
  EXPECT_EQ(inside, 1);
  EXPECT_EQ(threads_inside, 1u);  // the calling thread alone
  EXPECT_EQ(thread_count(), 2);   // restored
  // never more than the run has: asking for 8 under a limit of 2 gives 2
  with_thread_limit(8, [&] { inside = thread_count(); });
  EXPECT_EQ(inside, 2);
  // another thread does not see this thread's limit
  int other = 0;
  with_thread_limit(1, [&] { std::thread([&] { other = thread_count(); }).join(); });
  EXPECT_EQ(other, 2);
}

TEST(Parallel, AThreadLimitIsRestoredWhenItsWorkThrows) {
  ThreadLimit two(2);
  EXPECT_THROW(with_thread_limit(1, [] { throw std::runtime_error("x"); }), std::runtime_error);
  EXPECT_EQ(thread_count(), 2);
}

}  // namespace
}  // namespace wg
