// parallel_for over independent items with a fixed number of worker threads. Items are handed
// out in order from a shared counter; the first exception stops new items and is rethrown in the
// caller once all workers have finished.
#pragma once

#include <cstdint>
#include <functional>

namespace dul {

// jobs <= 0: every core. fn(i) runs once for each i in [0, n).
void parallel_for(int64_t n, int jobs, const std::function<void(int64_t)>& fn);

int resolve_jobs(int jobs);

}  // namespace dul
