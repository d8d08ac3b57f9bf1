// Progress of a long stage (images described, PCA passes, queries searched, ...). On a terminal (stderr is
// a tty) a bar-like line redrawn in place; in logs (stderr not a tty) a plain line at least every 30 s from a
// background thread, also while the stage makes no visible progress:
//   progress: <label>: <done>/<total> (<rate>/s, <elapsed> s elapsed, <left> s left)
// and one final line when a logged stage ran longer than the interval. Tick is thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>

namespace vpr {

class Progress {
 public:
  Progress(std::string label, size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void Tick(size_t n = 1);
  void Finish();
  static void SetEnabled(bool enabled);  // force the terminal line on / everything off (default: by tty)
  static void SetLogLines(bool on);            // force the plain log lines on / off (default: stderr not a tty
                                               // and the terminal line not forced)
  static void SetLogInterval(double seconds);  // plain-line interval in logs (default 30 s; tests)

 private:
  void Draw(bool final);
  std::string Line() const;
  void Heartbeat();
  std::string label_;
  size_t total_;
  std::atomic<size_t> done_{0};
  bool active_ = false, logged_ = false, finished_ = false;  // terminal line / plain log lines
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::thread heartbeat_;
};

}  // namespace vpr
