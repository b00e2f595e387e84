// core/runtime/torch_compat.h against the LibTorch it is built with (1.13 on Debian 12, 2.6 on Debian 13).
#include <gtest/gtest.h>

#include <ATen/Context.h>
#include <torch/optim/adamw.h>
#include <torch/torch.h>

#include "core/runtime/torch_compat.h"
#include "core/train/distributed.h"

namespace dul {
namespace {

TEST(TorchCompat, OptimizerStateKeyFindsTheOptimizersOwnEntry) {
  auto w = torch::randn({3}, torch::requires_grad());
  torch::optim::AdamW opt({w}, torch::optim::AdamWOptions(1e-3));
  w.square().sum().backward();
  opt.step();
  auto& state = opt.state();
  using Map = std::decay_t<decltype(state)>;
  ASSERT_EQ(state.size(), 1u);
  const auto it = state.find(compat::optimizer_state_key<Map>(w));
  ASSERT_NE(it, state.end());
  EXPECT_EQ(static_cast<torch::optim::AdamWParamState&>(*it->second).step(), 1);
}

// The shape that Debian 13's oneDNN gets wrong (core/runtime/torch_compat.h): with the library's check in
// force, the input gradient matches float64's.
TEST(TorchCompat, ConvolutionInputGradientsMatchFloat64) {
  const auto& check = compat::onednn_conv_check();
  EXPECT_EQ(at::globalContext().userEnabledMkldnn(),
            check.available ? check.passed : at::globalContext().userEnabledMkldnn());
  torch::manual_seed(0);
  for (const int64_t cout : {3, 4, 8, 32}) {
    const auto x = torch::randn({2, 32, 64, 64}, torch::requires_grad()), w = torch::randn({cout, 32, 3, 3}) * 0.1;
    const auto go = torch::randn({2, cout, 64, 64});
    torch::conv2d(x, w, {}, 1, 1).backward(go);
    const auto x64 = x.detach().to(torch::kDouble).requires_grad_();
    torch::conv2d(x64, w.to(torch::kDouble), {}, 1, 1).backward(go.to(torch::kDouble));
    const double err = (x.grad().to(torch::kDouble) - x64.grad()).abs().max().item<double>();
    EXPECT_LT(err, 1e-4) << cout << " output channels (oneDNN check: error " << check.max_error << ")";
  }
}

TEST(TorchCompat, CudaPeakIsUnknownWithoutCuda) {
#ifndef DUL_TORCH_CUDA
  EXPECT_EQ(compat::cuda_peak_allocated_bytes(0), -1);
#else
  GTEST_SKIP() << "a CUDA LibTorch: the GPU check measures the peak";
#endif
}

// The c10d group type of this LibTorch (ProcessGroup in 1.x, Backend in 2.x), with one rank.
TEST(TorchCompat, OneRankGlooGroupAllReducesBroadcastsAndShares) {
  DistEnv env;
  env.master_port = 29733;
  Distributed dist(env, "gloo", 30.0, /*even_alone=*/true);
  ASSERT_TRUE(dist.active());
  const auto t = torch::arange(5, torch::kFloat);
  EXPECT_TRUE(torch::equal(dist.all_reduce_sum(t.clone()), t));
  auto b = t.clone();
  dist.broadcast({b});
  EXPECT_TRUE(torch::equal(b, t));
  EXPECT_EQ(dist.share("k", "v"), "v");
  dist.barrier();
  Distributed alone(env, "gloo", 30.0);
  EXPECT_FALSE(alone.active());
}

}  // namespace
}  // namespace dul
