#include "util/progress.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>

namespace vpr {
namespace {
std::atomic<int> g_forced{-1};
}

void Progress::SetEnabled(bool enabled) { g_forced = enabled ? 1 : 0; }

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), last_draw_(start_) {
  active_ = g_forced >= 0 ? g_forced == 1 : ::isatty(STDERR_FILENO) == 1;
}

Progress::~Progress() { Finish(); }

void Progress::Tick(size_t n) {
  done_ += n;
  if (!active_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ > std::chrono::milliseconds(200) || done_ == total_) {
    last_draw_ = now;
    Draw(false);
  }
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  if (active_) Draw(true);
}

void Progress::Draw(bool final) {
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = secs > 0 ? done_ / secs : 0.0;
  const double eta = rate > 0 && total_ > done_ ? (total_ - done_) / rate : 0.0;
  std::fprintf(stderr, "\r%s: %zu/%zu (%.1f/s, %.0fs left)%s", label_.c_str(), done_, total_, rate, eta,
               final ? "\n" : "   ");
  std::fflush(stderr);
}

}  // namespace vpr
