#include "util/error.h"

namespace vpr::detail {

void CheckFailed(const char* cond, const char* file, int line, const std::string& msg) {
  // The user-facing message comes first; the source location helps bug reports.
  throw Error(fmt::format("{} [check '{}' failed at {}:{}]", msg, cond, file, line));
}

}  // namespace vpr::detail
