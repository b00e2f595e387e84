// diffusers' ControlNetModel: the sinusoidal time embedding and its MLP, the conditioning
// embedding (conv_in, six convs with every other one stride 2, a zero-initialised conv_out),
// conv_in, down blocks of resnets and spatial transformers (self-attention, cross-attention to
// the prompt tokens, GEGLU feed-forward), the mid block, and the zero convs. forward(z_t, t, H,
// C) returns the 12 down residuals, the mid residual, and the raw features the latent head and
// the pixel decoder read (the mid-block output and each down feature before its zero conv).
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>

#include "modules/controlnet_options.h"
#include "modules/module_family.h"
#include "modules/roles.h"
#include "modules/unet_blocks.h"

namespace dul {

class ControlNetImpl : public ControlNetRole {
 public:
  explicit ControlNetImpl(ControlNetConfig c);
  // z_t [B, 4, h, w]; t [B] (int64); tokens [B, N, cross_attention_dim]; cond [B, 3, 8h, 8w] in [0, 1].
  ControlNetOutput forward(const torch::Tensor& z_t, const torch::Tensor& t, const torch::Tensor& tokens,
                           const torch::Tensor& cond, ControlNetPass pass = ControlNetPass::All) override;
  const ControlNetConfig& config() const override { return c_; }
  // Channels of down_features, in order.
  std::vector<int64_t> feature_channels() const;
  // controlnet_cond_embedding: the condition's own encoder (its last conv starts at zero).
  torch::nn::Module& cond_embedding() { return *cond_embedding_; }

 private:
  class DownBlockImpl;
  ControlNetConfig c_;
  LoraConv2d conv_in{nullptr};
  std::shared_ptr<torch::nn::Module> time_embedding_, cond_embedding_, mid_block_;
  torch::nn::ModuleList down_blocks, controlnet_down_blocks;
  std::vector<std::shared_ptr<DownBlockImpl>> blocks_;
  std::vector<torch::nn::Conv2d> zero_convs_;
  torch::nn::Conv2d controlnet_mid_block{nullptr};
};
TORCH_MODULE(ControlNet);

}  // namespace dul
