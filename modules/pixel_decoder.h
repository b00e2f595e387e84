// D_img, the training-only pixel decoder: U-Net-style upsampling from the ControlNet's mid
// feature to the satellite image, fusing the ControlNet's multi-scale down features through
// skip connections (the last feature of each resolution, before its zero conv), each stage a
// residual block, a ConvNeXt block and CBAM attention; then plain upsampling to the image's
// resolution and a conv with tanh to 3 x H x W in [-1, 1].
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/normalization.h>

#include "modules/module_family.h"
#include "modules/roles.h"

namespace dul {

class ResBlockImpl : public torch::nn::Module {
 public:
  ResBlockImpl(int64_t in, int64_t out, int64_t groups);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::GroupNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, shortcut{nullptr};
};
TORCH_MODULE(ResBlock);

class ConvNextBlockImpl : public torch::nn::Module {
 public:
  explicit ConvNextBlockImpl(int64_t c);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d dwconv{nullptr};
  torch::nn::LayerNorm norm{nullptr};
  torch::nn::Linear pwconv1{nullptr}, pwconv2{nullptr};
  torch::Tensor gamma;
};
TORCH_MODULE(ConvNextBlock);

// Convolutional Block Attention Module: channel attention, then spatial attention.
class CbamImpl : public torch::nn::Module {
 public:
  CbamImpl(int64_t c, int64_t reduction = 8);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  torch::nn::Conv2d spatial{nullptr};
};
TORCH_MODULE(Cbam);

struct PixelDecoderConfig {
  std::vector<int64_t> feature_channels;  // the ControlNet's down features, in order
  std::vector<int64_t> feature_levels;    // their resolution level (0: the latent's)
  int64_t mid_channels = 0;
  int64_t width = 32;
  int64_t image_upsamples = 3;  // latent -> image: log2 of the VAE's downscale
  int64_t groups = 8;
};

class PixelDecoderImpl : public PixelDecoderRole {
 public:
  explicit PixelDecoderImpl(PixelDecoderConfig c);
  torch::Tensor forward(const torch::Tensor& mid, const std::vector<torch::Tensor>& features) override;

 private:
  PixelDecoderConfig c_;
  std::vector<int64_t> skip_index_;  // per level, the feature used as its skip
  torch::nn::Conv2d in_proj{nullptr}, out{nullptr};
  torch::nn::ModuleList stages, image_stages;
  std::vector<ResBlock> res_;
  std::vector<ConvNextBlock> next_;
  std::vector<Cbam> cbam_;
  std::vector<ResBlock> image_res_;
  torch::nn::GroupNorm out_norm{nullptr};
};
TORCH_MODULE(PixelDecoder);

}  // namespace dul
