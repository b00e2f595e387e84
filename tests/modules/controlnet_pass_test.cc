// ControlNetPass::MidOnly (the descriptors' pass) gives the full pass's mid feature, bit for bit,
// for both feature kinds, and skips the down outputs.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "core/config/component.h"
#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "modules/controlnet.h"
#include "modules/module_family.h"

namespace dul {
namespace {

TEST(ControlNetPass, MidOnlyGivesTheFullPassesMidFeature) {
  for (const std::string features : {"hidden", "residuals"}) {
    ComponentConfig spec("module", "controlnet");
    Field<ComponentConfig>::read(
        parse_yaml("type: controlnet\npreset: tiny\ntrainable: true\nfeatures: " + features + "\n", "t"), spec,
        "controlnet");
    BuildContext ctx;
    torch::manual_seed(0);
    auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component<ModuleFamily>(spec, ctx));
    {
      torch::NoGradGuard ng;
      for (auto& p : cn->parameters()) p.add_(torch::randn_like(p) * 0.05);  // zero convs non-zero
    }
    cn->eval();
    const auto z = torch::randn({2, 4, 8, 8}), t = torch::tensor({10, 500}, torch::kLong),
               h = torch::randn({2, 77, 64}), c = torch::rand({2, 3, 64, 64});
    torch::NoGradGuard ng;
    const ControlNetOutput all = cn->forward(z, t, h, c), mid = cn->forward(z, t, h, c, ControlNetPass::MidOnly);
    EXPECT_TRUE(torch::equal(all.mid_feature, mid.mid_feature)) << features;
    EXPECT_TRUE(mid.down_features.empty() && mid.down_residuals.empty()) << features;
    if (features == "residuals") EXPECT_TRUE(torch::equal(all.mid_residual, mid.mid_residual));
  }
}

}  // namespace
}  // namespace dul
