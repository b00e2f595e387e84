#include "core/runtime/runtime.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace dul {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The runtime line names OpenBLAS's kernels and says when OPENBLAS_CORETYPE forced them: a
// forced older family is a measured slowdown of every matrix product (docs/performance.md).
TEST(Runtime, NamesOpenBlasKernelsAndWhetherTheyWereForced) {
  (void)torch::mm(torch::ones({8, 8}), torch::ones({8, 8}));  // the BLAS is loaded and in use
  const std::string core = blas_core();
  ASSERT_FALSE(core.empty());
  EXPECT_NE(runtime_summary().find("OpenBLAS kernels " + core + ","), std::string::npos) << runtime_summary();
  if (core == "not OpenBLAS") GTEST_SKIP() << "LibTorch's BLAS here is not OpenBLAS";
  const char* forced = std::getenv("OPENBLAS_CORETYPE");
  if (forced && *forced) {
    EXPECT_NE(core.find(" (OPENBLAS_CORETYPE)"), std::string::npos) << core;
    EXPECT_EQ(lower(core).rfind(lower(forced), 0), 0U) << core << " against OPENBLAS_CORETYPE=" << forced;
  } else {
    EXPECT_EQ(core.find("OPENBLAS_CORETYPE"), std::string::npos) << core;
  }
}

}  // namespace
}  // namespace dul
