// The sd15 presets at 256 x 256: every module's output shape (the real shapes).
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "core/registry/build_context.h"
#include "modules/component_keys.h"
#include "modules/model.h"

namespace dul {
namespace {

TEST(Sd15, ControlNetAndHeadsAt256) {
  BuildContext ctx;
  ComponentConfig dummy;
  auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", Preset::Sd15));
  torch::NoGradGuard ng;
  const ControlNetOutput o = cn->forward(torch::randn({1, 4, 32, 32}), torch::tensor({300}, torch::kLong),
                                         torch::randn({1, 77, 768}), torch::rand({1, 3, 256, 256}));
  const std::vector<std::vector<int64_t>> expected = {
      {1, 320, 32, 32}, {1, 320, 32, 32}, {1, 320, 32, 32}, {1, 320, 16, 16}, {1, 640, 16, 16}, {1, 640, 16, 16},
      {1, 640, 8, 8},   {1, 1280, 8, 8},  {1, 1280, 8, 8},  {1, 1280, 4, 4},  {1, 1280, 4, 4},  {1, 1280, 4, 4}};
  ASSERT_EQ(o.down_residuals.size(), 12u);
  for (size_t i = 0; i < 12; ++i) EXPECT_EQ(o.down_residuals[i].sizes().vec(), expected[i]) << i;
  EXPECT_EQ(o.mid_residual.sizes(), (std::vector<int64_t>{1, 1280, 4, 4}));
  EXPECT_EQ(o.mid_feature.sizes(), (std::vector<int64_t>{1, 1280, 4, 4}));
  auto head = std::dynamic_pointer_cast<LatentHeadImpl>(build_component_alone("latent_head", Preset::Sd15));
  EXPECT_EQ(head->forward(o.mid_feature).sizes(), (std::vector<int64_t>{1, 4, 32, 32}));
  auto dec = std::dynamic_pointer_cast<PixelDecoderImpl>(build_component_alone("pixel_decoder", Preset::Sd15));
  EXPECT_EQ(dec->forward(o.mid_feature, o.down_features).sizes(), (std::vector<int64_t>{1, 3, 256, 256}));
}

TEST(Sd15, VaePromptEncoderProjectorCondEncoderAt256) {
  torch::NoGradGuard ng;
  auto vae = std::dynamic_pointer_cast<VaeImpl>(build_component_alone("vae", Preset::Sd15));
  const Posterior p = vae->encode(torch::rand({1, 3, 256, 256}) * 2 - 1);
  EXPECT_EQ(p.mean.sizes(), (std::vector<int64_t>{1, 4, 32, 32}));
  EXPECT_EQ(p.logvar.max().item<float>() <= 20.0f, true);
  auto enc = std::dynamic_pointer_cast<ResNet18Impl>(build_component_alone("prompt_encoder", Preset::Sd15));
  const PromptFeatures f = enc->forward(torch::rand({1, 3, 256, 256}) * 2 - 1);
  EXPECT_EQ(f.global.sizes(), (std::vector<int64_t>{1, 512}));
  EXPECT_EQ(f.spatial.sizes(), (std::vector<int64_t>{1, 512, 8, 8}));
  auto proj = std::dynamic_pointer_cast<ProjectorImpl>(build_component_alone("projector", Preset::Sd15));
  EXPECT_EQ(proj->forward(f).sizes(), (std::vector<int64_t>{1, 77, 768}));
  auto ce = std::dynamic_pointer_cast<CondEncoderImpl>(build_component_alone("cond_encoder", Preset::Sd15));
  EXPECT_EQ(ce->forward(torch::rand({1, 3, 256, 256}), torch::ones({1, 3})).sizes(),
            (std::vector<int64_t>{1, 3, 256, 256}));
}

}  // namespace
}  // namespace dul
