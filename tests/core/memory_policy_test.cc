#include "core/runtime/memory_policy.h"

#include <cstdlib>
#include <cstring>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dul {
namespace {

#if defined(__GLIBC__)
// Bytes glibc holds in mmapped blocks while a 64 MiB block is live.
size_t mmapped_while_holding_64_mib() {
  const size_t n = size_t(64) << 20;
  auto* p = static_cast<char*>(std::malloc(n));
  std::memset(p, 1, 4096);
  asm volatile("" : : "r"(p) : "memory");  // keeps the compiler from eliding the malloc / free pair
  const size_t held = mallinfo2().hblkhd;
  std::free(p);
  return held;
}

bool turned_off_here() {
  const char* v = std::getenv("DUL_KEEP_FREED_MEMORY");
  return v && std::strcmp(v, "0") == 0;
}

TEST(MemoryPolicy, OnByDefaultLargeBlocksStayInTheHeap) {
  if (turned_off_here()) GTEST_SKIP() << "turned off here";
  EXPECT_TRUE(keeps_freed_memory());
  EXPECT_LT(mmapped_while_holding_64_mib(), size_t(64) << 20);
}

// DUL_KEEP_FREED_MEMORY=0 leaves glibc's defaults: checked in a child process that starts so.
TEST(MemoryPolicy, TheEnvironmentSwitchLeavesGlibcsDefaults) {
  if (turned_off_here()) {
    EXPECT_FALSE(keeps_freed_memory());
    EXPECT_GE(mmapped_while_holding_64_mib(), size_t(64) << 20);
    return;
  }
  const std::string cmd = "DUL_KEEP_FREED_MEMORY=0 /proc/" + std::to_string(getpid()) +
                          "/exe --gtest_filter=MemoryPolicy.TheEnvironmentSwitchLeavesGlibcsDefaults >/dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST(MemoryPolicy, TheSwitchTurnsItOffAndOnAgain) {
  const bool before = keeps_freed_memory();
  set_keep_freed_memory(false);
  EXPECT_FALSE(keeps_freed_memory());
  set_keep_freed_memory(true);
  EXPECT_TRUE(keeps_freed_memory());
  EXPECT_LT(mmapped_while_holding_64_mib(), size_t(64) << 20);
  set_keep_freed_memory(before);
}
#endif

}  // namespace
}  // namespace dul
