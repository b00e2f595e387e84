// The `vae_pretrain:` and `prompt_encoder_pretrain:` sections: the self-supervised stand-ins for
// pretrained weights of experiments/stand_in_weights.h.
#pragma once

#include <cstdint>

#include "core/config/fields.h"

namespace dul {

struct VaePretrainOptions {
  int64_t steps = 0;  // 0: off (a VAE without weights stays at its seeded random initialisation)
  int64_t batch_size = 16;
  double lr = 2e-3;
  double kl_weight = 1e-4;
  int64_t scale_samples = 256;  // images whose latents give the scaling factor

  template <class V>
  void visit(V& v) {
    v("steps", steps,
      "synthetic worlds (dul demo, dul sweep) with no model.vae.weights: train the VAE this many steps on the training "
      "images before the method runs, as a stand-in for SD's pretrained VAE; 0: off");
    v("batch_size", batch_size, "images per step");
    v("lr", lr, "Adam learning rate (cosine decay after a 20-step warm-up)");
    v("kl_weight", kl_weight, "weight of the KL term beside the L1 reconstruction");
    v("scale_samples", scale_samples, "images whose latents set the scaling factor (1 / their std)");
  }
  void validate() const {
    require(steps >= 0, "steps", "must be >= 0, got {}", steps);
    require(batch_size >= 1, "batch_size", "must be >= 1, got {}", batch_size);
    require(lr > 0, "lr", "must be > 0, got {}", lr);
    require(kl_weight >= 0, "kl_weight", "must be >= 0, got {}", kl_weight);
    require(scale_samples >= 1, "scale_samples", "must be >= 1, got {}", scale_samples);
  }
};

// The `prompt_encoder_pretrain:` section: the stand-in for ImageNet weights of the prompt encoder.
struct PromptEncoderPretrainOptions {
  int64_t steps = 0;  // 0: off
  int64_t batch_size = 32;
  double lr = 2e-3;
  bool uav_images = false;  // the training UAV images join the satellites and prompts

  template <class V>
  void visit(V& v) {
    v("steps", steps,
      "synthetic worlds with no model.prompt_encoder.weights: pre-train the ResNet-18 this many steps to predict the "
      "(frozen) VAE's latent of a training satellite image or prompt from its feature map, as a stand-in for ImageNet "
      "weights; 0: off");
    v("batch_size", batch_size, "images per step");
    v("lr", lr, "Adam learning rate (cosine decay after a 20-step warm-up)");
    v("uav_images", uav_images,
      "learn from the training places' UAV images too (resized as prompts): more, and more varied, images than the "
      "satellites and prompts alone");
  }
  void validate() const {
    require(steps >= 0, "steps", "must be >= 0, got {}", steps);
    require(batch_size >= 1, "batch_size", "must be >= 1, got {}", batch_size);
    require(lr > 0, "lr", "must be > 0, got {}", lr);
  }
};

}  // namespace dul
