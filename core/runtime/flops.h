// A FLOP tally for benchmarks: layers add their multiply-adds (x 2) while a FlopCount is alive.
// Off by default; the check costs one relaxed atomic load per layer call.
#pragma once

#include <atomic>
#include <cstdint>

namespace dul {

namespace flops_detail {
inline std::atomic<bool>& enabled() {
  static std::atomic<bool> on{false};
  return on;
}
inline std::atomic<int64_t>& total() {
  static std::atomic<int64_t> n{0};
  return n;
}
}  // namespace flops_detail

inline void add_flops(int64_t n) {
  if (flops_detail::enabled().load(std::memory_order_relaxed)) flops_detail::total() += n;
}

class FlopCount {
 public:
  FlopCount() {
    flops_detail::total() = 0;
    flops_detail::enabled() = true;
  }
  ~FlopCount() { flops_detail::enabled() = false; }
  int64_t flops() const { return flops_detail::total().load(); }
};

}  // namespace dul
