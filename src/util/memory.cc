#include "util/memory.h"

#include <malloc.h>

namespace vpr {

void KeepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // One arena: per-thread arenas cannot hold blocks above 64 MB and would mmap them afresh for every image.
  mallopt(M_ARENA_MAX, 1);
}

}  // namespace vpr
