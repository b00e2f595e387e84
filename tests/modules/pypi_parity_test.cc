// Numerical parity with the PyPI references at SD-1.5's shapes (scripts/parity.sh): dul builds a
// module, gives every parameter random values, writes the weights and the inputs as safetensors
// and its own outputs; tests/reference/pypi_parity.py loads the same weights into diffusers (and
// peft), runs the same inputs and writes its outputs; the two are compared here in fp32.
// The tests skip unless the reference interpreter ($DUL_REFERENCE_PYTHON) has diffusers and peft.
//
// Tolerance: max |dul - reference| / max |reference| below 1e-4 per tensor. Both sides run fp32
// on the CPU, with different LibTorch versions (and so different convolution and GEMM kernels)
// where the build is Debian's; the largest error measured is written in docs/building.md.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/config/component.h"
#include "core/config/yaml_io.h"
#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "modules/component_keys.h"
#include "modules/controlnet.h"
#include "modules/lora.h"
#include "modules/module_family.h"
#include "modules/noise_schedule.h"
#include "modules/vae.h"
#include "modules/weights.h"
#include "tests/pypi_parity.h"
#include "tests/test_util.h"

namespace dul {
namespace {

using parity::compare;
using parity::run_case;
using parity::tensor_map;

#define SKIP_WITHOUT_REFERENCES()                               \
  if (!test::python_can_import("diffusers, peft, safetensors")) \
  GTEST_SKIP() << test::reference_python() << " lacks diffusers or peft (scripts/parity.sh installs them)"

TEST(PypiParity, Sd15ControlNetResidualsAtTwoTimestepsWithAndWithoutLora) {
  SKIP_WITHOUT_REFERENCES();
  test::TempDir d;
  torch::manual_seed(0);
  auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", Preset::Sd15));
  parity::randomize(*cn);  // the zero convs and the norms too: nothing the comparison could pass by being zero or one
  cn->eval();
  save_weights(*cn, d.file("controlnet.safetensors"));
  parity::write_json(d.file("config.json"), parity::diffusers_controlnet_config(cn->config()));
  // Two samples, each at its own timestep: t = 50 and t = 800.
  const torch::Tensor sample = torch::randn({2, 4, 32, 32}), t = torch::tensor({50, 800}, torch::kInt64);
  const torch::Tensor tokens = torch::randn({2, 77, 768}), cond = torch::rand({2, 3, 256, 256});
  save_safetensors(d.file("inputs.safetensors"),
                   {{"sample", sample}, {"timestep", t}, {"tokens", tokens}, {"cond", cond}});

  torch::NoGradGuard ng;
  NamedTensors ours;
  const ControlNetOutput base = cn->forward(sample, t, tokens, cond);
  for (size_t i = 0; i < base.down_residuals.size(); ++i)
    ours.emplace_back("down." + std::to_string(i), base.down_residuals[i]);
  ours.emplace_back("mid", base.mid_residual);

  // LoRA at the full config's rank and alpha scale 1; rank 8, alpha 16 here so that the scale
  // (alpha / r = 2) is part of what is compared. Random B: peft's and ours start at zero.
  const LoraSpec spec{8, 16.0, 0.0};
  LoraAdapterImpl lora(cn, {"to_q", "to_k", "to_v", "to_out.0"}, spec);
  for (auto& p : lora.adapter_parameters()) p.copy_(torch::randn_like(p) * 0.05);
  lora.save_adapter(d.file("lora.safetensors"));
  parity::write_json(
      d.file("lora.json"),
      {{"r", spec.rank}, {"lora_alpha", spec.alpha}, {"target_modules", {"to_q", "to_k", "to_v", "to_out.0"}}});
  const ControlNetOutput adapted = cn->forward(sample, t, tokens, cond);
  for (size_t i = 0; i < adapted.down_residuals.size(); ++i)
    ours.emplace_back("lora.down." + std::to_string(i), adapted.down_residuals[i]);
  ours.emplace_back("lora.mid", adapted.mid_residual);
  // The adapters must change the output, or the LoRA rows would compare the base model again.
  EXPECT_GT((adapted.mid_residual - base.mid_residual).abs().max().item<double>(),
            1e-2 * base.mid_residual.abs().max().item<double>());
  lora.merge();
  const std::map<std::string, torch::Tensor> merged = tensor_map(state_dict(*cn, false));
  for (const auto& layer : lora.adapted())
    ours.emplace_back("merged." + layer + ".weight", merged.at(layer + ".weight"));

  ASSERT_EQ(run_case("controlnet", d.path()), 0);
  const auto ref = tensor_map(load_safetensors(d.file("reference.safetensors")));
  ASSERT_EQ(ours.size(), ref.size());
  ASSERT_EQ(base.down_residuals.size(), 12u);
  ASSERT_EQ(lora.adapted().size(), 56u);  // 7 transformers (3 down blocks x 2, the mid block) x 2 attentions x 4
  // The merged weights are W + (alpha / r) B A on both sides: rounding only.
  for (const auto& [name, ten] : ours) compare(name, ten, ref.at(name), name.rfind("merged.", 0) == 0 ? 1e-6 : 1e-4);
}

TEST(PypiParity, Sd15ControlNetFromUnetCopiesWhatDiffusersCopies) {
  SKIP_WITHOUT_REFERENCES();
  test::TempDir d;
  // The reference makes a random SD-1.5 UNet2DConditionModel and ControlNetModel.from_unet(unet).
  ASSERT_EQ(run_case("from_unet", d.path()), 0);
  ComponentConfig spec("module", "controlnet");
  Field<ComponentConfig>::read(
      parse_yaml("type: controlnet\npreset: sd15\ninit_from_unet: " + d.file("unet.safetensors") + "\n", "t"), spec,
      "controlnet");
  BuildContext ctx;
  auto cn = build_component<ModuleFamily>(spec, ctx);
  const auto ours = tensor_map(state_dict(*cn));
  const auto ref = tensor_map(load_safetensors(d.file("controlnet_from_unet.safetensors")));
  ASSERT_EQ(ours.size(), ref.size());
  int64_t copied = 0, zero = 0, fresh = 0;
  for (const auto& [name, theirs] : ref) {
    ASSERT_TRUE(ours.count(name)) << name;
    const torch::Tensor& mine = ours.at(name);
    ASSERT_EQ(mine.sizes(), theirs.sizes()) << name;
    const bool zero_conv = name.rfind("controlnet_down_blocks.", 0) == 0 ||
                           name.rfind("controlnet_mid_block.", 0) == 0 ||
                           name.rfind("controlnet_cond_embedding.conv_out.", 0) == 0;
    if (zero_conv) {
      // Zero-initialised in both (diffusers' zero_module).
      EXPECT_EQ(theirs.abs().max().item<double>(), 0.0) << name;
      EXPECT_EQ(mine.abs().max().item<double>(), 0.0) << name;
      ++zero;
    } else if (name.rfind("controlnet_cond_embedding.", 0) == 0) {
      ++fresh;  // a fresh initialisation on both sides: shapes only
    } else {
      EXPECT_TRUE(torch::equal(mine, theirs)) << name << ": not the UNet's tensor";
      ++copied;
    }
  }
  EXPECT_EQ(zero, 28);   // 12 down zero convs + the mid one, weight and bias each, + conv_out's
  EXPECT_EQ(fresh, 14);  // conv_in and the six blocks of the conditioning embedding, weight and bias
  EXPECT_EQ(copied, static_cast<int64_t>(ref.size()) - zero - fresh);
}

TEST(PypiParity, Sd15VaePosteriorMeanScalingAndDecoder) {
  SKIP_WITHOUT_REFERENCES();
  test::TempDir d;
  torch::manual_seed(1);
  auto vae = std::dynamic_pointer_cast<VaeImpl>(build_component_alone("vae", Preset::Sd15));
  parity::randomize(*vae);
  vae->eval();
  save_weights(*vae, d.file("vae.safetensors"));
  const torch::Tensor image = torch::rand({1, 3, 256, 256}) * 2 - 1;
  save_safetensors(d.file("inputs.safetensors"), {{"image", image}});
  torch::NoGradGuard ng;
  const Posterior p = vae->encode(image);
  NamedTensors ours = {{"mean", p.mean},
                       {"logvar", p.logvar},
                       {"scaled_mean", p.mean * vae->config().scaling_factor},
                       {"decoded", vae->decode(p.mean)},
                       {"scaling_factor", torch::tensor(vae->config().scaling_factor, torch::kFloat64)}};
  ASSERT_EQ(run_case("vae", d.path()), 0);
  const auto ref = tensor_map(load_safetensors(d.file("reference.safetensors")));
  ASSERT_EQ(ours.size(), ref.size());
  for (const auto& [name, ten] : ours) compare(name, ten, ref.at(name), name == "scaling_factor" ? 0.0 : 1e-4);
}

TEST(PypiParity, DdpmAddNoiseAtSd15Betas) {
  SKIP_WITHOUT_REFERENCES();
  test::TempDir d;
  torch::manual_seed(2);
  auto sched = std::dynamic_pointer_cast<NoiseScheduleImpl>(build_component_alone("noise_schedule", Preset::Sd15));
  const torch::Tensor x0 = torch::randn({3, 4, 32, 32}), noise = torch::randn({3, 4, 32, 32});
  const torch::Tensor t = torch::tensor({0, 200, 999}, torch::kInt64);
  save_safetensors(d.file("inputs.safetensors"), {{"x0", x0}, {"noise", noise}, {"timestep", t}});
  NamedTensors ours = {{"noisy", sched->add_noise(x0, noise, t)},
                       {"alphas_cumprod", sched->alphas_cumprod().to(torch::kFloat32)},
                       {"betas", sched->betas().to(torch::kFloat32)}};
  ASSERT_EQ(run_case("ddpm", d.path()), 0);
  const auto ref = tensor_map(load_safetensors(d.file("reference.safetensors")));
  ASSERT_EQ(ours.size(), ref.size());
  // diffusers keeps the schedule in fp32 (linspace, square, cumprod): 1e-6 leaves room for the
  // rounding of a schedule computed in a wider type.
  for (const auto& [name, ten] : ours) compare(name, ten, ref.at(name), 1e-6);
}

}  // namespace
}  // namespace dul
