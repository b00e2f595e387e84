#include "core/denormals.h"

#include <cstdlib>
#include <cstring>

#include <ATen/Context.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace dul {

namespace {

bool wanted_from_env() {
  const char* v = std::getenv("DUL_FLUSH_DENORMALS");
  return !(v && (std::strcmp(v, "0") == 0 || std::strcmp(v, "off") == 0 || std::strcmp(v, "false") == 0));
}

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
[[maybe_unused]] const bool kApplied = (wanted_from_env() && at::globalContext().setFlushDenormal(true), true);
}  // namespace

}  // namespace dul
