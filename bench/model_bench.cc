// The sd15 ControlNet plus latent head at 256 x 256, batch 1, on CPU: forward time and achieved
// GFLOP/s, beside the GFLOP/s of one large convolution measured in the same run (the ceiling
// this machine's LibTorch reaches), and the tiny preset for comparison.
#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "core/flops.h"
#include "modules/component_keys.h"
#include "modules/controlnet.h"
#include "modules/heads.h"

using namespace dul;

int main() {
  const int threads = bench::setup_threads();
  torch::NoGradGuard ng;
  // Baseline: one large 3x3 convolution (320 -> 320 channels at 64 x 64).
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(320, 320, 3).padding(1));
  const auto x = torch::randn({1, 320, 64, 64});
  const double conv_flops = 2.0 * 320 * 320 * 9 * 64 * 64;
  auto tc = bench::measure([&] { conv(x); }, 2.0, 3);
  fmt::print("{} threads\n", threads);
  bench::report("baseline: conv3x3 320->320 @64x64", tc, nullptr, fmt::format("{:.1f} GFLOP/s", conv_flops / tc.median_s / 1e9));

  for (Preset p : {Preset::Tiny, Preset::Sd15}) {
    const bool sd = p == Preset::Sd15;
    auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", p));
    auto head = std::dynamic_pointer_cast<LatentHeadImpl>(build_component_alone("latent_head", p));
    cn->eval();
    head->eval();
    const int64_t dim = cn->config().cross_attention_dim;
    const auto z = torch::randn({1, 4, 32, 32}), t = torch::tensor({300}, torch::kLong), h = torch::randn({1, 77, dim}),
               c = torch::rand({1, 3, 256, 256});
    int64_t flops = 0;
    {
      FlopCount count;
      head->forward(cn->forward(z, t, h, c).mid_feature);
      flops = count.flops();
    }
    auto tm = bench::measure([&] { head->forward(cn->forward(z, t, h, c).mid_feature); }, sd ? 10.0 : 2.0, 3);
    bench::report(fmt::format("{} ControlNet + latent head @256, batch 1", sd ? "sd15" : "tiny"), tm, &tc,
                  fmt::format("{:.1f} GFLOP, {:.1f} GFLOP/s ({:.0f}% of the conv's)", flops / 1e9, flops / tm.median_s / 1e9,
                              100.0 * (flops / tm.median_s) / (conv_flops / tc.median_s)));
  }
  return 0;
}
