// dul's side of bench/reference_speed.sh: the sd15 ControlNet + latent head at 256 px, batch 1,
// on CPU, (a) forward (all outputs, as diffusers computes them, and the descriptors' mid-only
// pass) and (b) one LoRA training step (the ControlNet frozen with rank-8 adapters
// on to_q, to_k, to_v, to_out.0, the head trainable, AdamW). Writes its weights for the reference
// (diffusers + peft, bench/reference_speed.py) to load, and its timings as JSON.
//   reference_speed_bench OUT_DIR [--seconds S]
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "bench/bench_util.h"
#include "core/io/tensor_io.h"
#include "modules/component_keys.h"
#include "modules/controlnet.h"
#include "modules/heads.h"
#include "modules/lora.h"
#include "modules/weights.h"

using namespace dul;

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: reference_speed_bench OUT_DIR [--seconds S]\n");
    return 2;
  }
  const std::string out = argv[1];
  double seconds = 10.0;
  for (int i = 2; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
  const int threads = bench::setup_threads();
  torch::manual_seed(0);
  auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", Preset::Sd15));
  auto head = std::dynamic_pointer_cast<LatentHeadImpl>(build_component_alone("latent_head", Preset::Sd15));
  save_weights(*cn, out + "/controlnet.safetensors");
  save_weights(*head, out + "/head.safetensors");
  const ControlNetConfig& c = cn->config();
  const auto z = torch::randn({1, 4, 32, 32}), t = torch::tensor({300}, torch::kLong),
             h = torch::randn({1, 77, c.cross_attention_dim}), cond = torch::rand({1, 3, 256, 256});
  save_safetensors(out + "/inputs.safetensors", {{"sample", z}, {"timestep", t}, {"tokens", h}, {"cond", cond}});

  cn->eval();
  head->eval();
  auto fwd = bench::measure(
      [&] {
        torch::NoGradGuard ng;
        head->forward(cn->forward(z, t, h, cond).mid_feature);
      },
      seconds, 3);
  // What dul's descriptors run: the mid feature only, without the down blocks' zero convs.
  auto mid = bench::measure(
      [&] {
        torch::NoGradGuard ng;
        head->forward(cn->forward(z, t, h, cond, ControlNetPass::MidOnly).mid_feature);
      },
      seconds, 3);

  for (auto& p : cn->parameters()) p.set_requires_grad(false);
  LoraAdapterImpl lora(cn, {"to_q", "to_k", "to_v", "to_out.0"}, LoraSpec{8, 8.0, 0.0});
  std::vector<torch::Tensor> params = lora.adapter_parameters();
  for (auto& p : head->parameters()) params.push_back(p);
  torch::optim::AdamW opt(params, torch::optim::AdamWOptions(1e-4));
  auto step = bench::measure(
      [&] {
        opt.zero_grad();
        head->forward(cn->forward(z, t, h, cond).mid_feature).pow(2).mean().backward();
        opt.step();
      },
      seconds, 3);

  int64_t trainable = 0;
  for (const auto& p : params) trainable += p.numel();
  const nlohmann::json j = {{"threads", threads},
                            {"torch", TORCH_VERSION},
                            {"forward_s", fwd.median_s},
                            {"forward_min_s", fwd.min_s},
                            {"forward_runs", fwd.runs},
                            {"forward_mid_s", mid.median_s},
                            {"forward_mid_min_s", mid.min_s},
                            {"lora_step_s", step.median_s},
                            {"lora_step_min_s", step.min_s},
                            {"lora_step_runs", step.runs},
                            {"trainable", trainable},
                            {"adapted_layers", lora.adapted().size()}};
  std::ofstream(out + "/dul.json") << j.dump(2) << "\n";
  bench::report("dul: sd15 ControlNet + latent head @256, batch 1, forward", fwd);
  bench::report("dul: the same, the descriptors' pass (mid feature only)", mid);
  bench::report("dul: the same, one LoRA training step (AdamW)", step);
  return 0;
}
