#include "util/memory.h"

#include <malloc.h>

#include <fstream>
#include <string>

namespace vpr {

void KeepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // One arena: per-thread arenas cannot hold blocks above 64 MB and would mmap them afresh for every image.
  mallopt(M_ARENA_MAX, 1);
}

double ProcessStatusGiB(const char* key) {
  std::ifstream f("/proc/self/status");
  const std::string k(key);
  for (std::string line; std::getline(f, line);)
    if (line.rfind(k, 0) == 0) return std::stod(line.substr(k.size())) / (1024.0 * 1024.0);  // kB
  return -1;
}

}  // namespace vpr
