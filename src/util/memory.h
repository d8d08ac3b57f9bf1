// Process-wide allocator settings for the long-running programs (vprbench, benchmarks).
#pragma once

namespace vpr {

// Serve large blocks from the heap and keep freed memory for reuse. The per-image buffers (tens of MB of
// VLAD descriptors) would otherwise be mmap'd and unmapped for every image, and on virtual machines the
// resulting page faults cost more than the arithmetic (measured: VLAD stage 105 -> 45 ms per image).
void KeepFreedMemory();

// A "Vm...:" line of /proc/self/status in GiB, e.g. "VmHWM:" (peak resident set) or "VmRSS:"; -1 when absent.
double ProcessStatusGiB(const char* key);

}  // namespace vpr
