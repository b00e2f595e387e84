#include "bench/bench_util.h"

#include <algorithm>
#include <chrono>
#include <vector>

#include <fmt/format.h>

#include "core/runtime/runtime.h"

namespace dul::bench {

Timing measure(const std::function<void()>& fn, double min_total_s, int min_runs, bool warmup) {
  using clock = std::chrono::steady_clock;
  if (warmup) fn();
  std::vector<double> times;
  const auto start = clock::now();
  while (static_cast<int>(times.size()) < min_runs ||
         std::chrono::duration<double>(clock::now() - start).count() < min_total_s) {
    const auto t0 = clock::now();
    fn();
    times.push_back(std::chrono::duration<double>(clock::now() - t0).count());
    if (times.size() >= 1000) break;
  }
  std::sort(times.begin(), times.end());
  return Timing{times[times.size() / 2], times.front(), static_cast<int>(times.size())};
}

void report(const std::string& name, const Timing& t, const Timing* baseline, const std::string& extra) {
  std::string ratio = baseline ? fmt::format("  {:7.2f}x baseline", t.median_s / baseline->median_s) : "  (baseline)";
  fmt::print("{:<44} median {:10.4f} ms  min {:10.4f} ms  runs {:4}{}{}{}\n", name, 1e3 * t.median_s, 1e3 * t.min_s,
             t.runs, ratio, extra.empty() ? "" : "  ", extra);
}

int setup_threads() { return configure_threads(0); }

}  // namespace dul::bench
