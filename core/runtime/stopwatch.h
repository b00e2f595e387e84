// Wall-clock seconds since a steady_clock time point: the timings that logs and reports print.
#pragma once

#include <chrono>

namespace dul {

using SteadyClock = std::chrono::steady_clock;

inline double seconds_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

}  // namespace dul
