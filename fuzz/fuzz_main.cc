// One libFuzzer program per target; VPRBENCH_FUZZ_TARGET names it (fuzz/CMakeLists.txt). An exception other
// than vpr::Error escaping the entry point is a finding: it is printed and the program aborts, so libFuzzer
// keeps the input.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>
#include <typeinfo>

#include "entries.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const vpr::fuzz::Entry entry = vpr::fuzz::FindTarget(VPRBENCH_FUZZ_TARGET).entry;
  try {
    entry(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_%s: unnamed error escaped (%s): %s\n", VPRBENCH_FUZZ_TARGET, typeid(e).name(), e.what());
    std::abort();
  }
  return 0;
}
