#include "util/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace vpr {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};
std::mutex g_mutex;
std::vector<std::string> g_warnings;
}  // namespace

void SetLogLevel(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel GetLogLevel() { return static_cast<LogLevel>(g_level.load()); }

void LogMessage(LogLevel level, const std::string& msg) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (level == LogLevel::kWarn) g_warnings.push_back(msg);
  if (static_cast<int>(level) > g_level.load()) return;
  const char* tag = level == LogLevel::kWarn ? "warning: " : (level == LogLevel::kDebug ? "debug: " : "");
  std::fprintf(stderr, "%s%s\n", tag, msg.c_str());
}

std::vector<std::string> TakeWarnings() {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::string> out;
  out.swap(g_warnings);
  return out;
}

}  // namespace vpr
