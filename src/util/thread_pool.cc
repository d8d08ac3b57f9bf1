#include "util/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "util/error.h"

namespace vpr {

int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  if (const char* env = std::getenv("VPRBENCH_THREADS")) {
    try {
      size_t used = 0;
      const int t = std::stoi(env, &used);
      if (t > 0 && used == std::string(env).size()) return t;
    } catch (...) {
    }
    throw ConfigError(fmt::format("VPRBENCH_THREADS='{}' is not a positive integer", env));
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

void ParallelFor(size_t n, int threads, const std::function<void(size_t, int)>& fn) {
  if (n == 0) return;
  threads = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  if (threads == 1) {
    for (size_t i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](int worker) {
    while (!failed.load(std::memory_order_relaxed)) {
      const size_t i = next.fetch_add(1);
      if (i >= n) break;
      try {
        fn(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

void OrderedParallel(size_t n, int threads, size_t window, const std::function<void(size_t, int)>& produce,
                     const std::function<void(size_t)>& consume) {
  if (n == 0) return;
  window = std::max<size_t>(1, window);
  threads = std::max(1, std::min<int>(threads, static_cast<int>(std::min(n, window))));
  if (threads == 1) {
    for (size_t i = 0; i < n; ++i) {
      produce(i, 0);
      consume(i);
    }
    return;
  }
  std::mutex m;
  std::condition_variable cv;
  size_t next_claim = 0;     // next item a worker may start
  size_t consumed = 0;       // items [0, consumed) were consumed, their slots are free
  std::vector<char> ready(window, 0);
  bool failed = false;
  std::exception_ptr error;

  auto work = [&](int worker) {
    for (;;) {
      size_t i;
      {
        std::unique_lock<std::mutex> lock(m);
        cv.wait(lock, [&] { return failed || next_claim >= n || next_claim < consumed + window; });
        if (failed || next_claim >= n) return;
        i = next_claim++;
      }
      try {
        produce(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
        failed = true;
        cv.notify_all();
        return;
      }
      std::lock_guard<std::mutex> lock(m);
      ready[i % window] = 1;
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work, t);
  try {
    for (size_t i = 0; i < n; ++i) {
      {
        std::unique_lock<std::mutex> lock(m);
        cv.wait(lock, [&] { return failed || ready[i % window]; });
        if (failed) break;
      }
      consume(i);
      std::lock_guard<std::mutex> lock(m);
      ready[i % window] = 0;
      ++consumed;
      cv.notify_all();
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(m);
    if (!error) error = std::current_exception();
    failed = true;
    cv.notify_all();
  }
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace vpr
