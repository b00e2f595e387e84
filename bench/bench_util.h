// Timing helpers for bench/: every benchmark reports its subject as a ratio to a baseline
// measured in the same process, so numbers compare across machines.
#pragma once

#include <functional>
#include <string>

namespace dul::bench {

struct Timing {
  double median_s = 0;
  double min_s = 0;
  int runs = 0;
};

// Runs `fn` once to warm up (unless `warmup` is false), then until `min_total_s` has passed (at
// least `min_runs` times).
Timing measure(const std::function<void()>& fn, double min_total_s = 1.0, int min_runs = 3, bool warmup = true);

// "name  median  min  (x ratio vs baseline)"
void report(const std::string& name, const Timing& t, const Timing* baseline = nullptr, const std::string& extra = "");

// Threads from DUL_THREADS or every core.
int setup_threads();

}  // namespace dul::bench
