// The model's slots as roles. Each slot of DiffusionUavLoc (modules/model.h) holds its role's
// interface, so any module plugin that implements it plugs in: a second VAE, prompt encoder,
// ControlNet or head needs no change to the model, only `model.<slot>.type: <its name>`. The
// model checks the role when it builds a slot ("type 'x' is not a vae") and calls nothing else.
//
//   slot            role                 what the method asks of it
//   vae             VaeRole              encode -> posterior, decode, the latent space (config)
//   controlnet      ControlNetRole       forward(z_t, t, tokens, condition) -> mid and down features
//   lora            LoraRole             adapters on the ControlNet: parameters, peft state, merge
//   prompt_encoder  PromptEncoderRole    visual prompt -> global and spatial features
//   projector       ProjectorRole        features -> tokens [B, N, cross_attention_dim]
//   text_prompt     TextPromptRole       the text-prompt ablation's CLIP tokens -> tokens
//   cond_encoder    CondEncoderRole      g_theta: priors (+ their mask) -> ControlNet condition
//   latent_head     LatentHeadRole       R_omega: mid feature -> latent (the query descriptor)
//   pixel_decoder   PixelDecoderRole     mid + down features -> satellite image (training only)
//   noise           NoiseScheduleRole    t sampling and q(z_t | z_0)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <ATen/core/Generator.h>
#include <torch/nn/module.h>

#include "core/io/tensor_io.h"

namespace dul {

struct VaeConfig;
struct ControlNetConfig;
struct NoiseScheduleOptions;
struct LoraSpec;

struct Posterior {
  torch::Tensor mean, logvar;  // [B, latent, H/f, W/f]
  torch::Tensor sample(torch::Generator gen = {}) const;
};

struct PromptFeatures {
  torch::Tensor global;   // [B, F]
  torch::Tensor spatial;  // [B, F, h, w]
};

struct ControlNetOutput {
  std::vector<torch::Tensor> down_residuals;  // after the zero convs (what the UNet would add)
  torch::Tensor mid_residual;
  std::vector<torch::Tensor> down_features;  // the same points before the zero convs
  torch::Tensor mid_feature;                 // the mid block's output
};

class VaeRole : public torch::nn::Module {
 public:
  virtual Posterior encode(const torch::Tensor& image) = 0;       // image in [-1, 1]
  virtual torch::Tensor decode(const torch::Tensor& latent) = 0;  // unscaled latent -> image
  virtual const VaeConfig& config() const = 0;                    // latent channels, downscale, scaling factor
};

// What a ControlNet pass must produce: everything (training, where the pixel decoder reads the
// down features), or only the mid feature the latent head reads (descriptors), which skips the
// down blocks' zero convs.
enum class ControlNetPass { All, MidOnly };

class ControlNetRole : public torch::nn::Module {
 public:
  // z_t [B, C, h, w]; t [B] (int64); tokens [B, N, cross_attention_dim]; cond [B, 3, 8h, 8w] in [0, 1].
  // MidOnly: mid_feature (and mid_residual) only; the down lists stay empty.
  virtual ControlNetOutput forward(const torch::Tensor& z_t, const torch::Tensor& t, const torch::Tensor& tokens,
                                   const torch::Tensor& cond, ControlNetPass pass = ControlNetPass::All) = 0;
  virtual const ControlNetConfig& config() const = 0;
};

class LoraRole : public torch::nn::Module {
 public:
  virtual const LoraSpec& spec() const = 0;
  virtual std::vector<torch::Tensor> adapter_parameters() const = 0;
  virtual NamedTensors adapter_state() const = 0;  // peft names
  virtual void save_adapter(const std::string& path) const = 0;
  virtual void load_adapter(const std::string& path) = 0;
  virtual void merge() = 0;
  virtual void unmerge() = 0;
};

class PromptEncoderRole : public torch::nn::Module {
 public:
  virtual PromptFeatures forward(const torch::Tensor& image) = 0;  // image [B, 3, H, W] in [-1, 1]
  virtual int64_t feature_dim() const = 0;
  bool frozen = true;  // frozen: its features may be cached (modules/prompt_feature_cache.h)
};

class ProjectorRole : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const PromptFeatures& f) = 0;  // -> [B, tokens, dim]
  virtual int64_t tokens() const = 0;                          // 0: as many as the feature map has
  virtual int64_t dim() const = 0;
};

class TextPromptRole : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const torch::Tensor& tokens) = 0;  // [B, N, D] -> [B, N, D]
  virtual int64_t tokens() const = 0;
  virtual int64_t dim() const = 0;
};

class CondEncoderRole : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const torch::Tensor& priors, const torch::Tensor& mask) = 0;
};

class LatentHeadRole : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const torch::Tensor& mid_feature) = 0;
};

class PixelDecoderRole : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const torch::Tensor& mid, const std::vector<torch::Tensor>& features) = 0;
};

class NoiseScheduleRole : public torch::nn::Module {
 public:
  virtual torch::Tensor add_noise(const torch::Tensor& x0, const torch::Tensor& noise,
                                  const torch::Tensor& t) const = 0;
  virtual torch::Tensor sample_t(int64_t batch, torch::Generator& gen) const = 0;  // int64 [batch]
  virtual const NoiseScheduleOptions& options() const = 0;
};

}  // namespace dul
