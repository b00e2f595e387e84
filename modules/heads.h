// The small trainable components of the method:
//   projector    P_psi: the prompt encoder's feature -> N x D tokens that replace the text
//                       embedding (D = the ControlNet's cross-attention width)
//   cond_encoder g_theta: the prior stack (edge, semantic, depth) and its missing-prior mask
//                       -> the ControlNet's three-channel condition in [0, 1]
//   latent_head  R_omega: the ControlNet's mid-block feature -> a latent in the VAE space
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/normalization.h>

#include "modules/heads_options.h"
#include "modules/module_family.h"
#include "modules/prompt_encoder.h"
#include "modules/roles.h"
#include "modules/unet_blocks.h"

namespace dul {

class ProjectorImpl : public ProjectorRole {
 public:
  ProjectorImpl(ProjectorKind kind, int64_t feature_dim, int64_t tokens, int64_t dim, int64_t hidden, int64_t layers,
                int64_t heads, bool positional = true);
  torch::Tensor forward(const PromptFeatures& f) override;                                   // -> [B, tokens, dim]
  int64_t tokens() const override { return kind_ == ProjectorKind::Spatial ? 0 : tokens_; }  // 0: spatial, h * w + 1
  int64_t dim() const override { return dim_; }

 private:
  ProjectorKind kind_;
  int64_t tokens_, dim_;
  bool positional_;
  // mlp
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  // query transformer: learned queries attend to the spatial feature map; spatial: kv_proj alone
  torch::Tensor queries;
  torch::nn::Linear kv_proj{nullptr};
  std::vector<Attention> cross_;
  std::vector<FeedForward> ff_;
  std::vector<torch::nn::LayerNorm> norms_;
  torch::nn::ModuleList cross_attn, feed_forward, layer_norms;
  torch::nn::LayerNorm norm{nullptr};
};
TORCH_MODULE(Projector);

class CondEncoderImpl : public CondEncoderRole {
 public:
  CondEncoderImpl(int64_t width, int64_t layers, bool presence_planes = true);
  // priors [B, 3, H, W] in [0, 1], mask [B, 3] -> [B, 3, H, W] in [0, 1]
  torch::Tensor forward(const torch::Tensor& priors, const torch::Tensor& mask) override;

 private:
  torch::nn::ModuleList convs;
  std::vector<torch::nn::Conv2d> layers_;
  torch::nn::Conv2d out{nullptr};
  bool presence_planes_;
};
TORCH_MODULE(CondEncoder);

class LatentHeadImpl : public LatentHeadRole {
 public:
  LatentHeadImpl(int64_t in, int64_t width, int64_t upsamples, int64_t latent_channels, int64_t groups);
  torch::Tensor forward(const torch::Tensor& mid_feature) override;

 private:
  torch::nn::Conv2d in_proj{nullptr}, out{nullptr};
  torch::nn::ModuleList stages;
  std::vector<torch::nn::Conv2d> convs_;
  std::vector<torch::nn::GroupNorm> norms_;
  torch::nn::ModuleList norms;
};
TORCH_MODULE(LatentHead);

}  // namespace dul
