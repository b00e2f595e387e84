// Stable Diffusion's AutoencoderKL with diffusers' parameter names: encoder, quant_conv, the
// diagonal Gaussian posterior (first half of the channels the mean, second the log-variance,
// clamped to [-30, 20] as diffusers does), post_quant_conv and decoder. Images in [-1, 1];
// latents are scaled by scaling_factor (0.18215 for SD 1.5) for the diffusion path.
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>

#include "modules/module_family.h"
#include "modules/roles.h"
#include "modules/unet_blocks.h"

namespace dul {

struct VaeConfig {
  std::vector<int64_t> block_out{128, 256, 512, 512};
  int64_t layers_per_block = 2;
  int64_t latent_channels = 4;
  int64_t groups = 32;
  double scaling_factor = 0.18215;
  static VaeConfig preset(Preset p);
  int64_t downscale() const { return int64_t(1) << (block_out.size() - 1); }
};

class VaeImpl : public VaeRole {
 public:
  explicit VaeImpl(VaeConfig c);
  Posterior encode(const torch::Tensor& image) override;       // image in [-1, 1]
  torch::Tensor decode(const torch::Tensor& latent) override;  // unscaled latent -> image
  const VaeConfig& config() const override { return c_; }

 private:
  class EncoderImpl;
  class DecoderImpl;
  VaeConfig c_;
  std::shared_ptr<torch::nn::Module> encoder_, decoder_;
  torch::nn::Conv2d quant_conv{nullptr}, post_quant_conv{nullptr};
};
TORCH_MODULE(Vae);

}  // namespace dul
