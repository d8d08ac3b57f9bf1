// Errors are exceptions whose message names the offending file, dataset path, image and the expected and
// actual values (COLMAP's THROW_CHECK style), so a user can fix their input without a debugger.
#pragma once

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <stdexcept>
#include <string>

namespace vpr {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Thrown for invalid configuration values (the message names the key and the value).
class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what) : Error(what) {}
};

// Thrown for bad input files (the message names the file and where inside it).
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what) {}
};

template <typename... Args>
[[noreturn]] void Throw(fmt::format_string<Args...> f, Args&&... args) {
  throw Error(fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
[[noreturn]] void ThrowInput(fmt::format_string<Args...> f, Args&&... args) {
  throw InputError(fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
[[noreturn]] void ThrowConfig(fmt::format_string<Args...> f, Args&&... args) {
  throw ConfigError(fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace vpr

// VPR_CHECK(cond, "format", args...): throws vpr::Error with the formatted message and the condition text.
#define VPR_CHECK(cond, ...)                                                               \
  do {                                                                                     \
    if (!(cond)) ::vpr::detail::CheckFailed(#cond, __FILE__, __LINE__, fmt::format(__VA_ARGS__)); \
  } while (0)

namespace vpr::detail {
[[noreturn]] void CheckFailed(const char* cond, const char* file, int line, const std::string& msg);
}
