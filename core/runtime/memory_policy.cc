#include "core/runtime/memory_policy.h"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "core/runtime/env_switch.h"

namespace dul {

namespace {

bool g_keep = false;

bool keep_wanted_from_env() {
  return env_switch_state("DUL_KEEP_FREED_MEMORY") != 0;
}  // a bad value: refused by the CLI

}  // namespace

bool keeps_freed_memory() { return g_keep; }

void set_keep_freed_memory(bool on) {
  if (!on && !g_keep) return;  // never turned on: glibc's own (dynamic) thresholds stay untouched
#if defined(__GLIBC__)
  // glibc's defaults: mmap above 128 KiB (a dynamic threshold), up to 65,536 mappings, trim
  // the heap's top above 128 KiB.
  mallopt(M_MMAP_MAX, on ? 0 : 65536);
  mallopt(M_TRIM_THRESHOLD, on ? 1 << 30 : 128 * 1024);
  mallopt(M_TOP_PAD, on ? 64 << 20 : 0);
  if (!on) malloc_trim(0);  // what was kept goes back now, so that later blocks take the defaults' path
  g_keep = on;
#else
  g_keep = false;  // other C libraries keep their own policy
  (void)on;
#endif
}

std::string heap_huge_pages() {
  const char* t = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = t ? t : "";
  const std::string key = "glibc.malloc.hugetlb=";
  const size_t at = tunables.find(key);
  if (at == std::string::npos || tunables.compare(at + key.size(), 1, "0") == 0)
    return "off (GLIBC_TUNABLES does not set glibc.malloc.hugetlb; the dul router sets it)";
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");  // e.g. "always [madvise] never"
  std::string modes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (modes.find("[never]") != std::string::npos) return "off (the kernel's THP mode is never)";
  return modes.empty() ? "asked for (THP mode unknown)" : "on";
}

namespace {
// Before main: every process that links dul starts with the policy the environment asks for.
[[maybe_unused]] const bool kKeepApplied = (set_keep_freed_memory(keep_wanted_from_env()), true);
}  // namespace

}  // namespace dul
