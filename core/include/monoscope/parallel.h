// Monoscope: parallel loops over independent items, on one persistent pool of threads.
//
//   std::vector<double> out(n);
//   parallelFor(n, threads, [&](std::size_t i) { out[i] = work(i); });
//
// Calls f(i) once for every i in [0, n), on at most `threads` threads: the calling thread and
// up to threads - 1 workers of a process-wide pool that is started on first use, grows to the
// largest count asked for and is reused by every later call (no thread is started per call).
// Items are claimed one at a time in increasing order, but run concurrently and finish in any
// order: f must write only its own item's slot, so the result does not depend on `threads`.
// threads <= 1 (or n <= 1) runs the loop on the calling thread, in order.
//
// f may itself call parallelFor, and several threads may call it at once: a caller never waits
// for a worker that has not joined its loop, so nothing deadlocks; the caller alone finishes
// the loop when every worker is busy. The first exception thrown by f stops the claiming of
// further items and is rethrown to the caller once the items already running have returned.
#pragma once

#include <cstddef>
#include <functional>

namespace monoscope {

void parallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& f);

}  // namespace monoscope
