#include "core/runtime/denormals.h"

#include <ATen/Context.h>

#include "core/runtime/env_switch.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace dul {

namespace {

bool flush_wanted_from_env() {
  return env_switch_state("DUL_FLUSH_DENORMALS") != 0;
}  // a bad value: refused by the CLI

}  // namespace

bool flushes_denormals() {
#if defined(__SSE__)
  constexpr unsigned kFtz = 0x8000, kDaz = 0x0040;  // MXCSR flush-to-zero and denormals-are-zero
  return (_mm_getcsr() & (kFtz | kDaz)) == (kFtz | kDaz);
#else
  return false;
#endif
}

namespace {
// Before main, on the main thread: threads made later (OpenMP's, the loaders') inherit the
// floating-point environment of the thread that creates them.
[[maybe_unused]] const bool kFlushApplied =
    (flush_wanted_from_env() && at::globalContext().setFlushDenormal(true), true);
}  // namespace

}  // namespace dul
