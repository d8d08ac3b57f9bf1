// A progress line on stderr when it is a terminal (images done, rate, ETA); silent otherwise so that logs
// and CI output stay clean.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace vpr {

class Progress {
 public:
  Progress(std::string label, size_t total);
  ~Progress();
  void Tick(size_t n = 1);
  void Finish();
  static void SetEnabled(bool enabled);  // force on/off (default: stderr is a tty)

 private:
  void Draw(bool final);
  std::string label_;
  size_t total_, done_ = 0;
  bool active_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace vpr
