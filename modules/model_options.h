// The model's config: which plugin fills each slot, and the options of the model itself.
// Torch-free, so dul-lite resolves experiment configs without LibTorch.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "core/config/component.h"
#include "core/config/fields.h"
#include "modules/component_options.h"

namespace dul {

enum class InferenceNoise { Zero, Seeded };
inline const EnumTable<InferenceNoise>& enum_table(InferenceNoise) {
  static const EnumTable<InferenceNoise> t = {{"zero", InferenceNoise::Zero}, {"seeded", InferenceNoise::Seeded}};
  return t;
}

struct ModelConfig {
  Preset preset = Preset::Tiny;  // default preset of every component that does not set its own
  ComponentConfig vae{"module", "vae"};
  ComponentConfig controlnet{"module", "controlnet"};
  ComponentConfig lora{"module", "lora", true};
  ComponentConfig prompt_encoder{"module", "prompt_encoder"};
  ComponentConfig projector{"module", "projector"};
  ComponentConfig text_prompt{"module", "none", /*can_be_none=*/true};
  ComponentConfig cond_encoder{"module", "cond_encoder"};
  ComponentConfig latent_head{"module", "latent_head"};
  ComponentConfig pixel_decoder{"module", "pixel_decoder", true};
  ComponentConfig noise{"module", "noise_schedule"};
  bool sample_posterior = false;  // z0 from the UAV image's posterior: a sample, or its mean
  InferenceNoise inference_noise = InferenceNoise::Seeded;
  int64_t noise_seed = 0;                  // the fixed noise of the query descriptors
  std::map<std::string, double> lr_scale;  // per component: multiplies the optimizer's lr
  // The frozen prompt encoder's features per prompt (modules/prompt_feature_cache.h). Off by
  // default: on the demo's tiny ResNet-18 it measured slower (docs/performance.md).
  int64_t prompt_cache_mb = 0;

  template <class V>
  void visit(V& v) {
    v("preset", preset, "tiny or sd15, for every component that sets none itself");
    v("vae", vae, "Stable Diffusion VAE (frozen)");
    v("controlnet", controlnet, "ControlNet (frozen; LoRA adapters train)");
    v("lora", lora, "LoRA adapters on the ControlNet (none: no adapters)");
    v("prompt_encoder", prompt_encoder, "ResNet-18 of the visual prompt");
    v("projector", projector, "prompt feature -> tokens");
    v("text_prompt", text_prompt,
      "text-prompt ablation: CLIP tokens from the dataset replace prompt_encoder + projector (none: off)");
    v("cond_encoder", cond_encoder, "g_theta: priors -> ControlNet condition");
    v("latent_head", latent_head, "R_omega: mid feature -> latent");
    v("pixel_decoder", pixel_decoder, "D_img: training-only image decoder (none: off)");
    v("noise", noise, "the DDPM noise schedule");
    v("sample_posterior", sample_posterior, "z0 = a sample of the UAV image's posterior (else its mean)");
    v("inference_noise", inference_noise, "query descriptors: zero noise, or one seeded noise tensor for all queries");
    v("noise_seed", noise_seed, "seed of the inference noise");
    v("lr_scale", lr_scale, "per-component learning-rate multipliers, e.g. {lora: 1.0, projector: 0.5}");
    v("prompt_cache_mb", prompt_cache_mb,
      "keep the frozen prompt encoder's features of each distinct prompt, up to this many MiB, on CPU (0: off; "
      "measured slower on the tiny preset, docs/performance.md)");
  }
  void validate() const { require(prompt_cache_mb >= 0, "prompt_cache_mb", "must be >= 0"); }
};

}  // namespace dul
