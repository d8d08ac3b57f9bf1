// A bounded read-ahead queue: one background thread reads items 0, 1, 2, ... in order while other threads
// work on the items already read, so that a pipeline runs at max(read, compute) rather than their sum.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>

namespace vpr {

// Items [0, n) are read by `read(i)` on one thread in index order, with at most `max_items` read but not yet
// taken and, beyond the first such item, at most `max_bytes` of them (`bytes(item)`). Take(i) blocks until item
// i is read and hands it over; every item is taken or dropped exactly once, from any thread and in any order.
// No deadlock as long as every untaken item before the one a thread waits for is eventually taken or dropped
// (as when consumers claim items in index order, like OrderedParallel). An exception from read(i) is rethrown
// by Take(i) and by every Take of a later item (reading stops there); items before it are handed over as
// usual. The destructor stops the reader (it finishes the item in progress) and joins it.
template <typename T>
class Prefetcher {
 public:
  Prefetcher(size_t n, size_t max_items, size_t max_bytes, std::function<T(size_t)> read,
             std::function<size_t(const T&)> bytes)
      : n_(n), max_items_(max_items < 1 ? 1 : max_items), max_bytes_(max_bytes), read_(std::move(read)),
        bytes_(std::move(bytes)), thread_([this] { Run(); }) {}
  Prefetcher(const Prefetcher&) = delete;
  Prefetcher& operator=(const Prefetcher&) = delete;
  ~Prefetcher() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  T Take(size_t i) {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return ready_.count(i) > 0 || (error_ && i >= failed_at_); });
    const auto it = ready_.find(i);
    if (it == ready_.end()) std::rethrow_exception(error_);
    T item = std::move(it->second.first);
    held_bytes_ -= it->second.second;
    ready_.erase(it);
    lock.unlock();
    cv_.notify_all();
    return item;
  }

  // Item i will not be taken: freed if read, skipped by the reader if not yet read.
  void Drop(size_t i) {
    {
      std::lock_guard<std::mutex> lock(m_);
      const auto it = ready_.find(i);
      if (it != ready_.end()) {
        held_bytes_ -= it->second.second;
        ready_.erase(it);
      } else {
        dropped_.insert(i);
      }
    }
    cv_.notify_all();
  }

 private:
  bool HasRoom() const { return ready_.empty() || (ready_.size() < max_items_ && held_bytes_ < max_bytes_); }

  void Run() {
    for (size_t i = 0; i < n_; ++i) {
      {
        std::unique_lock<std::mutex> lock(m_);
        cv_.wait(lock, [&] { return stop_ || HasRoom(); });
        if (stop_) return;
        if (dropped_.erase(i)) continue;
      }
      try {
        T item = read_(i);
        const size_t b = bytes_(item);
        std::lock_guard<std::mutex> lock(m_);
        if (!dropped_.erase(i)) {
          held_bytes_ += b;
          ready_.emplace(i, std::make_pair(std::move(item), b));
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(m_);
        error_ = std::current_exception();
        failed_at_ = i;
        cv_.notify_all();
        return;
      }
      cv_.notify_all();
    }
  }

  const size_t n_, max_items_, max_bytes_;
  const std::function<T(size_t)> read_;
  const std::function<size_t(const T&)> bytes_;
  std::mutex m_;
  std::condition_variable cv_;
  std::map<size_t, std::pair<T, size_t>> ready_;  // read, not yet taken: item and its bytes
  std::set<size_t> dropped_;                       // dropped before they were read
  size_t held_bytes_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  size_t failed_at_ = 0;
  std::thread thread_;  // last: starts after every other member is initialised
};

}  // namespace vpr
