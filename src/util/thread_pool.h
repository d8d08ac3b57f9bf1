// Parallel loops whose results never depend on the number of threads: work is split into items by index,
// each item writes only its own output, and ordered consumers see items in index order.
#pragma once

#include <cstddef>
#include <functional>

namespace vpr {

// Threads to use: `requested` if > 0, else $VPRBENCH_THREADS if set, else the hardware concurrency.
int ResolveThreads(int requested = 0);

// Runs fn(i, worker) for i in [0, n) on `threads` workers (dynamic scheduling). worker in [0, threads).
// The first exception thrown by any item is rethrown after all workers stop.
void ParallelFor(size_t n, int threads, const std::function<void(size_t i, int worker)>& fn);

// Streams n items through `produce` in parallel and hands them to `consume` in index order on the calling
// thread, with at most `window` items produced but not yet consumed (bounded memory). `produce` must store
// its result in a slot owned by the caller (indexed by i % window); `consume(i)` reads slot i % window.
void OrderedParallel(size_t n, int threads, size_t window, const std::function<void(size_t i, int worker)>& produce,
                     const std::function<void(size_t i)>& consume);

}  // namespace vpr
