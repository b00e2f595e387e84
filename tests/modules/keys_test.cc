// The sd15 presets' parameter names and shapes equal the reference implementations', line for
// line (diffusers' AutoencoderKL and ControlNetModel, torchvision's ResNet-18).
#include <gtest/gtest.h>

#include <sstream>

#include "core/io/tensor_io.h"
#include "modules/component_keys.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::string keys_of(const std::string& module, Preset p) {
  auto m = build_component_alone(module, p);
  std::string out;
  for (const auto& [name, t] : component_tensors(module, *m)) out += name + "\t" + shape_string(t.sizes()) + "\n";
  return out;
}

TEST(Keys, Sd15VaeMatchesDiffusers) {
  EXPECT_EQ(keys_of("vae", Preset::Sd15), test::read_text(test::source_path("tests/data/manifests/vae_sd15.tsv")));
}

TEST(Keys, Sd15ControlNetMatchesDiffusers) {
  EXPECT_EQ(keys_of("controlnet", Preset::Sd15),
            test::read_text(test::source_path("tests/data/manifests/controlnet_sd15.tsv")));
}

TEST(Keys, PromptEncoderMatchesTorchvisionResNet18) {
  EXPECT_EQ(keys_of("prompt_encoder", Preset::Sd15),
            test::read_text(test::source_path("tests/data/manifests/resnet18_torchvision.tsv")));
}

TEST(Keys, LoraUsesPeftNames) {
  const std::string k = keys_of("lora", Preset::Tiny);
  EXPECT_NE(
      k.find("base_model.model.down_blocks.0.attentions.0.transformer_blocks.0.attn1.to_q.lora_A.weight\t[4, 32]"),
      std::string::npos)
      << k.substr(0, 500);
  EXPECT_NE(k.find("attn2.to_out.0.lora_B.weight\t[32, 4]"), std::string::npos);
  EXPECT_EQ(k.find("ff.net"), std::string::npos);  // only the attention projections by default
}

}  // namespace
}  // namespace dul
