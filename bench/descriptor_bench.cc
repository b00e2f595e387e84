// What one image costs at evaluation, with the sd15 preset at 256 px on this machine's CPU: a
// query descriptor (VAE encoder of the UAV image, the prompt's ResNet-18 and projector, g_theta,
// the ControlNet at t*, the latent head) and a satellite descriptor (the VAE encoder's posterior
// mean), batch 1 and batch 8, against the tiny preset's query descriptor as the baseline.
// docs/scale-out.md multiplies these out for University-1652.
#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "modules/model.h"

using namespace dul;

int main() {
  const int threads = bench::setup_threads();
  fmt::print("{} threads\n", threads);
  torch::NoGradGuard ng;
  bench::Timing baseline;
  for (const std::string preset : {"tiny", "sd15"}) {
    const ModelConfig cfg = parse_options<ModelConfig>(parse_yaml("preset: " + preset + "\n", "bench"), "model");
    BuildContext ctx;
    DiffusionUavLoc m(cfg, ctx);
    m->eval();
    const int64_t size = preset == "tiny" ? 64 : 256;
    for (const int64_t b : {int64_t{1}, int64_t{8}}) {
      torch::manual_seed(0);
      const auto uav = torch::rand({b, 3, size, size}) * 2 - 1, prompt = torch::rand({b, 3, size, size}) * 2 - 1,
                 priors = torch::rand({b, 3, size, size}), mask = torch::ones({b, 3}),
                 sat = torch::rand({b, 3, size, size}) * 2 - 1;
      const auto q =
          bench::measure([&] { m->predict_latent(uav, prompt, priors, mask); }, preset == "tiny" ? 1.0 : 8.0, 3);
      const auto s = bench::measure([&] { m->satellite_latent(sat); }, preset == "tiny" ? 1.0 : 8.0, 3);
      if (preset == "tiny" && b == 1) baseline = q;
      const std::string what = fmt::format("{} @{}, batch {}", preset, size, b);
      bench::report(what + ": query descriptor", q, &baseline, fmt::format("{:.3f} s per image", q.median_s / b));
      bench::report(what + ": satellite descriptor", s, &baseline, fmt::format("{:.3f} s per image", s.median_s / b));
    }
  }
  return 0;
}
