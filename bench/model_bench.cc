// The sd15 ControlNet plus latent head at 256 x 256, batch 1, on CPU: forward and forward +
// backward (into the LoRA-free ControlNet's own weights, the heaviest case) time and achieved
// GFLOP/s, beside the GFLOP/s of one large convolution measured in the same run (the ceiling
// this machine's LibTorch reaches), and the tiny preset for comparison; then each pass's time
// per LibTorch operator (self time, core/runtime/op_shares.h).
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "core/runtime/flops.h"
#include "core/runtime/op_shares.h"
#include "core/runtime/runtime.h"
#include "modules/component_keys.h"
#include "modules/controlnet.h"
#include "modules/heads.h"

using namespace dul;

int main() {
  const int threads = bench::setup_threads();
  std::string shares;
  // Baseline: one large 3x3 convolution (320 -> 320 channels at 64 x 64).
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(320, 320, 3).padding(1));
  const auto x = torch::randn({1, 320, 64, 64});
  const double conv_flops = 2.0 * 320 * 320 * 9 * 64 * 64;
  auto tc = bench::measure(
      [&] {
        torch::NoGradGuard ng;
        conv(x);
      },
      2.0, 3);
  fmt::print("{} threads, OpenBLAS kernels {}\n", threads, blas_core());
  bench::report("baseline: conv3x3 320->320 @64x64", tc, nullptr,
                fmt::format("{:.1f} GFLOP/s", conv_flops / tc.median_s / 1e9));

  for (Preset p : {Preset::Tiny, Preset::Sd15}) {
    const bool sd = p == Preset::Sd15;
    auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", p));
    auto head = std::dynamic_pointer_cast<LatentHeadImpl>(build_component_alone("latent_head", p));
    cn->eval();
    head->eval();
    for (auto& p : cn->parameters()) p.set_requires_grad(true);
    for (auto& p : head->parameters()) p.set_requires_grad(true);
    const int64_t dim = cn->config().cross_attention_dim;
    const auto z = torch::randn({1, 4, 32, 32}), t = torch::tensor({300}, torch::kLong), h = torch::randn({1, 77, dim}),
               c = torch::rand({1, 3, 256, 256});
    auto forward = [&] {
      torch::NoGradGuard ng;
      head->forward(cn->forward(z, t, h, c).mid_feature);
    };
    auto train = [&] {
      head->forward(cn->forward(z, t, h, c).mid_feature).pow(2).mean().backward();
      for (auto& p : cn->parameters()) p.mutable_grad() = torch::Tensor();
      for (auto& p : head->parameters()) p.mutable_grad() = torch::Tensor();
    };
    int64_t flops = 0;
    {
      FlopCount count;
      forward();
      flops = count.flops();
    }
    // Backward: two products per forward one (the gradients of the input and of the weights).
    const double train_flops = 3.0 * flops;
    const std::string what = fmt::format("{} ControlNet + latent head @256, batch 1", sd ? "sd15" : "tiny");
    auto tm = bench::measure(forward, sd ? 10.0 : 2.0, 3);
    bench::report(what + ", forward", tm, &tc,
                  fmt::format("{:.1f} GFLOP, {:.1f} GFLOP/s ({:.1f}% of the conv's)", flops / 1e9,
                              flops / tm.median_s / 1e9, 100.0 * (flops / tm.median_s) / (conv_flops / tc.median_s)));
    auto tt = bench::measure(train, sd ? 20.0 : 2.0, 3);
    bench::report(
        what + ", forward + backward", tt, &tc,
        fmt::format("{:.1f} GFLOP, {:.1f} GFLOP/s ({:.1f}% of the conv's)", train_flops / 1e9,
                    train_flops / tt.median_s / 1e9, 100.0 * (train_flops / tt.median_s) / (conv_flops / tc.median_s)));
    for (auto& [name, fn] : std::vector<std::pair<std::string, std::function<void()>>>{{"forward", forward},
                                                                                       {"forward + backward", train}}) {
      OpShares ops;
      fn();
      shares += fmt::format("  {}, {}: self time per op\n{}", sd ? "sd15" : "tiny", name, ops.table(12));
    }
    if (sd) {  // which calls: the same ops keyed by their input shapes
      OpShares ops(OpShares::By::Shape);
      forward();
      shares += fmt::format("  sd15, forward: self time per op and input shapes\n{}", ops.table(20));
    }
  }
  fmt::print("{}", shares);
  return 0;
}
