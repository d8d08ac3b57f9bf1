// The fuzzed entry points, one per reader (docs/robustness.md, "Hostile files"). Each takes the bytes of one
// input file and runs the reader the way vprbench does, plus the accessors that convert what was read. A named
// error (vpr::Error) is the expected answer to a bad file and is caught here; anything else escapes and is a
// finding: another exception, a crash, a sanitizer report, a leak or a hang. The libFuzzer programs
// (fuzz_*.cc, clang build only) and the replay test (tests/fuzz, normal build) call the same functions.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vpr::fuzz {

using Entry = void (*)(std::string_view bytes);

struct Target {
  std::string name;       // "pickle", "npy", ...: fuzz_<name>, tests/data/fuzz/<name>/
  std::string extension;  // file name extension of the reader's input (".pkl", ".h5", ...)
  Entry entry;
};

const std::vector<Target>& Targets();
const Target& FindTarget(std::string_view name);  // throws for an unknown name

}  // namespace vpr::fuzz
