#include <worldgen/core/parallel.h>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace wg {

namespace {
std::atomic<int> g_thread_limit{0};  // the innermost ThreadLimit's count, 0: none
thread_local int t_thread_limit = 0;  // this thread's with_thread_limit count, 0: none

#ifdef WG_PARALLEL_STD_THREADS
// The ThreadSanitizer build also keeps oneTBB to one thread, the caller's (docs/decisions.md 58):
// what still runs on TBB there is our dependencies' (OpenVDB's counts, statistics and pruning,
// Embree's builds), and a worker of theirs reading a task body on the caller's stack is ordered
// by libtbb, uninstrumented, so TSan reports the caller's next use of that stack as a race whose
// other stack it cannot restore (and so no suppression can name). Never destroyed: it must
// outlive every static that might still call into TBB at exit.
const bool g_tbb_serial = [] {
  new tbb::global_control(tbb::global_control::max_allowed_parallelism, 1);
  return true;
}();
#endif
}  // namespace

struct ThreadLimit::Impl {
  std::unique_ptr<tbb::global_control> control;
  int previous = 0;
};

ThreadLimit::ThreadLimit(int threads) : m_impl(std::make_unique<Impl>()) {
  m_impl->previous = g_thread_limit.load();
  if (threads > 0) {
    m_impl->control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
    g_thread_limit = threads;
  }
}
ThreadLimit::~ThreadLimit() { g_thread_limit = m_impl->previous; }

int thread_count() {
  if (t_thread_limit > 0) return t_thread_limit;
  const int limit = g_thread_limit.load();
  if (limit > 0) return limit;
#ifdef WG_PARALLEL_STD_THREADS
  (void)g_tbb_serial;
  return int(std::max(2u, std::thread::hardware_concurrency()));  // what parallel_for below uses
#else
  return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
#endif
}

#ifndef WG_PARALLEL_STD_THREADS

void parallel_for(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body) {
  if (n == 0) return;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, grain == 0 ? 1 : grain),
                    [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); },
                    tbb::simple_partitioner());
}

#else

// The ThreadSanitizer build's loops (docs/decisions.md 58): oneTBB hands tasks between threads
// inside libtbb, which is not instrumented, so TSan cannot see that ordering and reports every
// loop body. Here the same bodies run on std::threads taking fixed chunks of `grain` from an
// atomic counter, joined at the end: the ordering TSan must see is its own (thread creation,
// join, the atomic), and a race between chunks of our code is still a race.
void parallel_for(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body) {
  if (n == 0) return;
  grain = std::max<size_t>(grain, 1);
  const size_t chunks = (n + grain - 1) / grain;
  const size_t threads = std::min<size_t>(chunks, size_t(thread_count()));
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    for (size_t c = next++; c < chunks; c = next++) {
      try {
        body(c * grain, std::min(n, (c + 1) * grain));
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = chunks;
      }
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

#endif

void with_thread_limit(int threads, const std::function<void()>& fn) {
  threads = std::max(1, std::min(threads, thread_count()));
  const int previous = t_thread_limit;
  t_thread_limit = threads;
  struct Restore {
    int previous;
    ~Restore() { t_thread_limit = previous; }
  } restore{previous};
#ifdef WG_PARALLEL_STD_THREADS
  fn();  // parallel_for reads the limit through thread_count()
#else
  tbb::task_arena arena(threads);
  arena.execute(fn);
#endif
}

void parallel_tasks(size_t n, size_t workers, const std::function<void(size_t)>& task) {
  workers = std::clamp<size_t>(workers, 1, std::max<size_t>(n, 1));
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    for (size_t i = next++; i < n; i = next++) {
      try {
        task(i);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace wg
