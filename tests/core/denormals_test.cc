#include "core/runtime/denormals.h"

#include <cstdlib>
#include <cstring>
#include <limits>
#include <thread>

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace dul {
namespace {

bool denormals_kept_here() {
  const char* v = std::getenv("DUL_FLUSH_DENORMALS");
  return v && std::strcmp(v, "0") == 0;
}

TEST(Denormals, FlushedOnEveryThreadByDefault) {
  if (denormals_kept_here()) GTEST_SKIP() << "turned off here";
  EXPECT_TRUE(flushes_denormals());
  bool worker = false;
  std::thread([&] { worker = flushes_denormals(); }).join();
  EXPECT_TRUE(worker);
  // Through LibTorch's own intra-op threads: a subnormal times one is zero.
  const float tiny = std::numeric_limits<float>::denorm_min() * 1000;
  const torch::Tensor t = torch::full({1 << 16}, tiny) * 1.0f;
  EXPECT_EQ(t.abs().max().item<float>(), 0.0f);
}

}  // namespace
}  // namespace dul
