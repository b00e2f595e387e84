#include <gtest/gtest.h>

#include <cmath>

#include "experiments/grad_norms.h"

namespace dul {
namespace {

TEST(GradNorms, GroupsFollowTheSlotsAndTheControlNetsTwoInputs) {
  EXPECT_EQ(grad_norm_group("projector.proj.weight"), "projector");
  EXPECT_EQ(grad_norm_group("latent_head.conv.bias"), "latent_head");
  EXPECT_EQ(grad_norm_group("controlnet.down_blocks.0.attentions.0.transformer_blocks.0.attn2.to_k.weight"),
            "controlnet.cross_attention");
  EXPECT_EQ(grad_norm_group("controlnet.controlnet_cond_embedding.conv_in.weight"), "controlnet.cond_embedding");
  EXPECT_EQ(grad_norm_group("controlnet.down_blocks.0.attentions.0.transformer_blocks.0.attn1.to_k.weight"),
            "controlnet.other");
}

struct Two : torch::nn::Module {
  torch::nn::Linear projector{nullptr}, latent_head{nullptr};
  Two() {
    projector = register_module("projector", torch::nn::Linear(3, 2));
    latent_head = register_module("latent_head", torch::nn::Linear(2, 1));
  }
};

// The norm of each group is that of all its gradients together; parameters without a gradient
// (frozen parts) are left out.
TEST(GradNorms, EachGroupsNormIsTheNormOfItsGradients) {
  Two m;
  m.latent_head->weight.set_requires_grad(false);
  m.latent_head->forward(m.projector->forward(torch::ones({4, 3}))).sum().backward();
  const auto norms = gradient_norms(m);
  ASSERT_EQ(norms.size(), 2u);
  EXPECT_EQ(norms[0].first, "latent_head");  // its bias alone
  EXPECT_NEAR(norms[0].second, m.latent_head->bias.grad().norm().item<double>(), 1e-6);
  EXPECT_EQ(norms[1].first, "projector");
  const double w = m.projector->weight.grad().norm().item<double>(), b = m.projector->bias.grad().norm().item<double>();
  EXPECT_NEAR(norms[1].second, std::sqrt(w * w + b * b), 1e-6);
}

}  // namespace
}  // namespace dul
