// What model components provide to the components built after them (core/registry/build_context.h):
// the dimensions that come from another component, so that neither YAML nor a second preset
// table repeats them.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <torch/nn/module.h>

namespace dul {

// From the ControlNet: its token width, its mid block's channels and stride, and the channels
// and strides of the features it hands to the pixel decoder.
struct ControlNetShape {
  static constexpr const char* what = "the ControlNet's dimensions (model.controlnet)";
  int64_t cross_attention_dim = 0;
  int64_t mid_channels = 0;
  int64_t downscale = 0;  // of the mid feature against the latent
  std::vector<int64_t> feature_channels, feature_levels;
};

// The ControlNet itself, for the adapters that wrap its layers.
struct ControlNetModule {
  static constexpr const char* what = "the ControlNet module (model.controlnet)";
  std::shared_ptr<torch::nn::Module> module;
};

// From the VAE: its latent's channels and its downscale against the image.
struct VaeShape {
  static constexpr const char* what = "the VAE's latent shape (model.vae)";
  int64_t latent_channels = 0;
  int64_t downscale = 0;
};

// From the prompt encoder: the width of the features the projector turns into tokens.
struct PromptFeatureWidth {
  static constexpr const char* what = "the prompt encoder's feature width (model.prompt_encoder)";
  int64_t dim = 0;
};

}  // namespace dul
