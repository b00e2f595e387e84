// The building blocks of Stable Diffusion's VAE and ControlNet, with diffusers' parameter names
// and registration order (so state_dict order matches too): ResnetBlock2D, Downsample2D,
// Upsample2D, Attention, GEGLU feed-forward, BasicTransformerBlock, Transformer2DModel, and the
// sinusoidal timestep embedding. Linear and conv layers are LoRA-capable (modules/lora_layers.h).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/dropout.h>
#include <torch/nn/modules/normalization.h>
#include <torch/nn/pimpl.h>

#include "modules/lora_layers.h"

namespace dul {

// ResnetBlock2D (diffusers models/resnet.py): GroupNorm, SiLU, conv; plus the time embedding
// added after the first conv; a 1x1 conv_shortcut when the channel count changes.
class ResnetBlockImpl : public torch::nn::Module {
 public:
  ResnetBlockImpl(int64_t in, int64_t out, int64_t temb_channels, int64_t groups, double eps);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb = {});

 private:
  torch::nn::GroupNorm norm1{nullptr}, norm2{nullptr};
  LoraConv2d conv1{nullptr}, conv2{nullptr}, conv_shortcut{nullptr};
  LoraLinear time_emb_proj{nullptr};
};
TORCH_MODULE(ResnetBlock);

// Downsample2D: a stride-2 3x3 conv named "conv"; padding 0 pads right and bottom first (the VAE).
class DownsampleImpl : public torch::nn::Module {
 public:
  DownsampleImpl(int64_t channels, int64_t padding);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  LoraConv2d conv{nullptr};
  int64_t padding_;
};
TORCH_MODULE(Downsample);

// Upsample2D: nearest x2, then a 3x3 conv named "conv".
class UpsampleImpl : public torch::nn::Module {
 public:
  explicit UpsampleImpl(int64_t channels);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  LoraConv2d conv{nullptr};
};
TORCH_MODULE(Upsample);

struct AttentionOptions {
  int64_t query_dim = 0;
  int64_t cross_dim = 0;  // 0: self-attention
  int64_t heads = 1, dim_head = 0;
  bool bias = false;        // of to_q / to_k / to_v (to_out.0 always has one)
  int64_t norm_groups = 0;  // > 0: a group_norm on spatial inputs (the VAE's mid attention)
  double eps = 1e-6;
  bool residual = false;  // add the input back (the VAE's mid attention)
};

// diffusers' Attention: [B, N, C] tokens (or [B, C, H, W] maps, flattened and restored).
class AttentionImpl : public torch::nn::Module {
 public:
  explicit AttentionImpl(const AttentionOptions& o);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& context = {});

 private:
  AttentionOptions o_;
  torch::nn::GroupNorm group_norm{nullptr};
  LoraLinear to_q{nullptr}, to_k{nullptr}, to_v{nullptr};
  torch::nn::ModuleList to_out;
  LoraLinear out_proj{nullptr};
};
TORCH_MODULE(Attention);

// GEGLU: proj to 2 x inner; the first half times GELU of the second.
class GegluImpl : public torch::nn::Module {
 public:
  GegluImpl(int64_t dim, int64_t inner);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  LoraLinear proj{nullptr};
};
TORCH_MODULE(Geglu);

// FeedForward: net = [GEGLU, Dropout, Linear].
class FeedForwardImpl : public torch::nn::Module {
 public:
  FeedForwardImpl(int64_t dim, int64_t mult = 4);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::ModuleList net;
  Geglu geglu{nullptr};
  LoraLinear out{nullptr};
};
TORCH_MODULE(FeedForward);

// 2-D sinusoidal codes [h*w, c]: the first half of the channels encode the row, the second the
// column, at geometric frequencies (attention over a bag of tokens is otherwise blind to where a
// token or a query lies).
torch::Tensor position_codes(int64_t h, int64_t w, int64_t c, const torch::TensorOptions& opts);

// BasicTransformerBlock: self-attention, cross-attention to the prompt tokens, feed-forward,
// each after a LayerNorm and with a residual.
class TransformerBlockImpl : public torch::nn::Module {
 public:
  TransformerBlockImpl(int64_t dim, int64_t heads, int64_t dim_head, int64_t cross_dim);
  // query_codes ([1, N, dim], optional): added to the cross-attention's queries only.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& context, const torch::Tensor& query_codes = {});

 private:
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr};
  Attention attn1{nullptr}, attn2{nullptr};
  FeedForward ff{nullptr};
};
TORCH_MODULE(TransformerBlock);

// Transformer2DModel with a 1x1 conv proj_in / proj_out (SD 1.5's use_linear_projection=False).
// With query_positions the cross-attention's queries also carry position_codes() of their pixel
// (parameter-free; SD has none): a query can then find the prompt token of its own place in the
// prompt, which lies in the satellite's frame, not the UAV image's.
class Transformer2DImpl : public torch::nn::Module {
 public:
  Transformer2DImpl(int64_t channels, int64_t heads, int64_t cross_dim, int64_t groups, bool query_positions = false);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& context);

 private:
  torch::nn::GroupNorm norm{nullptr};
  LoraConv2d proj_in{nullptr}, proj_out{nullptr};
  bool query_positions_ = false;
  torch::nn::ModuleList transformer_blocks;
  TransformerBlock block{nullptr};
};
TORCH_MODULE(Transformer2D);

// Sinusoidal timestep embedding with flip_sin_to_cos=True, freq_shift=0: [cos | sin].
torch::Tensor timestep_embedding(const torch::Tensor& t, int64_t dim);

}  // namespace dul
