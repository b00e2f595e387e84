// Numerical parity with diffusers: tests/data/diffusers_tiny_reference.safetensors holds a tiny
// AutoencoderKL and a tiny ControlNetModel (random weights, the configs of our tiny presets),
// inputs, and the outputs diffusers computed from them (Debian's PyTorch 1.13). Our modules,
// loaded with the same weights, must reproduce those outputs.
#include <gtest/gtest.h>

#include <map>

#include <torch/torch.h>

#include "core/io/tensor_io.h"
#include "modules/component_keys.h"
#include "modules/controlnet.h"
#include "modules/vae.h"
#include "modules/weights.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::map<std::string, torch::Tensor> fixture() {
  std::map<std::string, torch::Tensor> out;
  for (auto& [n, t] : load_safetensors(test::source_path("tests/data/diffusers_tiny_reference.safetensors")))
    out[n] = t;
  return out;
}

// Max abs difference relative to the reference's largest magnitude.
double rel_err(const torch::Tensor& a, const torch::Tensor& ref) {
  return (a - ref).abs().max().item<double>() / std::max(1e-12, ref.abs().max().item<double>());
}

TEST(DiffusersParity, TinyVae) {
  auto ref = fixture();
  auto vae = std::dynamic_pointer_cast<VaeImpl>(build_component_alone("vae", Preset::Tiny));
  const std::string file = test::source_path("tests/data/diffusers_tiny_reference.safetensors");
  const LoadReport r = load_weights(*vae, file, LoadOptions{true, "vae.", {}});
  ASSERT_TRUE(r.ok()) << r.summary();
  EXPECT_EQ(r.loaded, 180);
  vae->eval();
  torch::NoGradGuard ng;
  const Posterior p = vae->encode(ref.at("vae_in.image"));
  EXPECT_LT(rel_err(p.mean, ref.at("vae_out.mean")), 1e-4);
  EXPECT_LT(rel_err(p.logvar, ref.at("vae_out.logvar")), 1e-4);
  EXPECT_LT(rel_err(vae->decode(p.mean), ref.at("vae_out.decoded")), 1e-4);
}

TEST(DiffusersParity, TinyControlNet) {
  auto ref = fixture();
  auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", Preset::Tiny));
  const std::string file = test::source_path("tests/data/diffusers_tiny_reference.safetensors");
  const LoadReport r = load_weights(*cn, file, LoadOptions{true, "controlnet.", {}});
  ASSERT_TRUE(r.ok()) << r.summary();
  EXPECT_EQ(r.loaded, 170);
  cn->eval();
  torch::NoGradGuard ng;
  const ControlNetOutput o =
      cn->forward(ref.at("cn_in.sample"), ref.at("cn_in.timestep"), ref.at("cn_in.tokens"), ref.at("cn_in.cond"));
  ASSERT_EQ(o.down_residuals.size(), 6u);
  for (size_t i = 0; i < 6; ++i)
    EXPECT_LT(rel_err(o.down_residuals[i], ref.at("cn_out.down." + std::to_string(i))), 1e-4) << "down " << i;
  EXPECT_LT(rel_err(o.mid_residual, ref.at("cn_out.mid")), 1e-4);
}

}  // namespace
}  // namespace dul
