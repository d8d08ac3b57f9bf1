#include "util/progress.h"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace vpr {
namespace {
std::atomic<int> g_forced{-1};
std::atomic<int> g_log{-1};
std::atomic<double> g_interval{30.0};
}  // namespace

void Progress::SetEnabled(bool enabled) { g_forced = enabled ? 1 : 0; }
void Progress::SetLogLines(bool on) { g_log = on ? 1 : 0; }
void Progress::SetLogInterval(double seconds) { g_interval = seconds; }

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), last_draw_(start_) {
  const int forced = g_forced;
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  active_ = forced >= 0 ? forced == 1 : tty;
  const int log = g_log;
  logged_ = log >= 0 ? log == 1 : forced < 0 && !tty;
  if (logged_) heartbeat_ = std::thread([this] { Heartbeat(); });
}

Progress::~Progress() { Finish(); }

void Progress::Tick(size_t n) {
  const size_t done = done_ += n;
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ > std::chrono::milliseconds(200) || done == total_) {
    last_draw_ = now;
    Draw(false);
  }
}

void Progress::Finish() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_) return;
    finished_ = true;
    if (active_) Draw(true);
  }
  cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
}

std::string Progress::Line() const {
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const size_t done = done_;
  const double rate = secs > 0 ? done / secs : 0.0;
  const double eta = rate > 0 && total_ > done ? (total_ - done) / rate : 0.0;
  return fmt::format("{}: {}/{} ({:.1f}/s, {:.0f} s elapsed, {} left)", label_, done, total_, rate, secs,
                     rate > 0 ? fmt::format("{:.0f} s", eta) : std::string("? s"));
}

void Progress::Draw(bool final) {
  std::fprintf(stderr, "\r%s%s", Line().c_str(), final ? "\n" : "   ");
  std::fflush(stderr);
}

// Logs: a plain line every interval while the stage runs, and a last one if it ran longer than that.
void Progress::Heartbeat() {
  std::unique_lock<std::mutex> lock(mu_);
  bool printed = false;
  while (!finished_) {
    const auto wait = std::chrono::duration<double>(static_cast<double>(g_interval));
    if (cv_.wait_for(lock, wait, [this] { return finished_; })) break;
    std::fprintf(stderr, "progress: %s\n", Line().c_str());
    std::fflush(stderr);
    printed = true;
  }
  if (printed) {
    std::fprintf(stderr, "progress: %s done\n", Line().c_str());
    std::fflush(stderr);
  }
}

}  // namespace vpr
