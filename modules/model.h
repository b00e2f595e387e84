// The DiffusionUavLoc model, assembled from the `model:` section: the frozen VAE and ControlNet
// (with trainable LoRA adapters), the prompt encoder and projector (visual prompt -> tokens that
// replace text), g_theta (priors -> condition), the latent head and the training-only pixel
// decoder. Components are built in dependency order and pass their dimensions on through the
// build context, so YAML never repeats them.
//
//   training step:  H = P(E(prompt)); z0 = VAE(uav); z_t = add_noise(z0, eps, t); C = g(priors)
//                   f = ControlNet(z_t, t, H, C); z^_s = R(f.mid); I^_s = D(f.mid, f.down)
//                   target: mu_s = VAE posterior mean of the satellite (x scaling factor)
//   descriptors:    query = z^_s at the fixed t*; satellite = mu_s
#pragma once

#include <string>
#include <vector>

#include <torch/nn/module.h>
#include <torch/types.h>

#include "core/config/component.h"
#include "core/optim/optimizer.h"
#include "modules/controlnet.h"
#include "modules/heads.h"
#include "modules/text_prompt.h"
#include "modules/lora.h"
#include "modules/noise_schedule.h"
#include "modules/pixel_decoder.h"
#include "modules/prompt_encoder.h"
#include "modules/prompt_feature_cache.h"
#include "modules/roles.h"
#include "modules/vae.h"

namespace dul {

enum class InferenceNoise { Zero, Seeded };
const EnumTable<InferenceNoise>& enum_table(InferenceNoise);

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
  int64_t noise_seed = 0;         // the fixed noise of the query descriptors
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
    v("text_prompt", text_prompt, "text-prompt ablation: CLIP tokens from the dataset replace prompt_encoder + projector (none: off)");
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

struct TrainOutputs {
  torch::Tensor pred_latent, target_latent, pred_image, t;
};

class DiffusionUavLocImpl : public torch::nn::Module {
 public:
  explicit DiffusionUavLocImpl(const ModelConfig& cfg, BuildContext& ctx);

  // A full training forward pass. Each sample's t, noise and posterior sample come from its own
  // seed, so a sample draws the same whatever batch (or rank) it lands in.
  TrainOutputs forward_train(const torch::Tensor& uav, const torch::Tensor& prompt, const torch::Tensor& priors,
                             const torch::Tensor& prior_mask, const torch::Tensor& satellite,
                             const std::vector<uint64_t>& sample_seeds);
  // z^_s at a fixed t (t < 0: the schedule's t*), for query descriptors.
  torch::Tensor predict_latent(const torch::Tensor& uav, const torch::Tensor& prompt, const torch::Tensor& priors,
                               const torch::Tensor& prior_mask, int64_t t = -1);
  // mu_s x scaling factor, for satellite descriptors and the latent target.
  torch::Tensor satellite_latent(const torch::Tensor& satellite);
  torch::Tensor decode_latent(const torch::Tensor& scaled_latent);  // for visual reports
  // Where the ControlNet responds on the UAV image: the channel mean of |its first feature|,
  // [B, h, w] at the latent's resolution (for the visual reports' heatmaps).
  torch::Tensor uav_response(const torch::Tensor& uav, const torch::Tensor& prompt, const torch::Tensor& priors,
                             const torch::Tensor& prior_mask, int64_t t = -1);

  // One param group per trainable component, with its lr scale.
  ParamGroups param_groups() const;
  // Parameter counts per component: {name, total, trainable}.
  std::vector<std::tuple<std::string, int64_t, int64_t>> parameter_report() const;
  // Names of the trainable tensors in state_dict naming (what a checkpoint saves by default).
  std::vector<std::string> trainable_names() const;

  const ModelConfig& config() const { return cfg_; }
  // Call after writing the prompt encoder's weights: its cached features are stale then.
  void clear_prompt_cache();
  // Off where the prompts never repeat (randomly jittered or cropped in training): each miss
  // costs a forward pass of its own there, where a batch would share one.
  void disable_prompt_cache() { prompt_cache_.reset(); }
  const PromptFeatureCache* prompt_cache() const { return prompt_cache_.get(); }
  // The slots, each a role (modules/roles.h) that any plugin of it fills.
  std::shared_ptr<VaeRole> vae;
  std::shared_ptr<ControlNetRole> controlnet;
  std::shared_ptr<LoraRole> lora;  // lives inside the ControlNet (not a child of the model)
  std::shared_ptr<PromptEncoderRole> prompt_encoder;
  std::shared_ptr<ProjectorRole> projector;
  std::shared_ptr<TextPromptRole> text_prompt;  // set: the text-prompt ablation; prompt_encoder and projector are absent
  std::shared_ptr<CondEncoderRole> cond_encoder;
  std::shared_ptr<LatentHeadRole> latent_head;
  std::shared_ptr<PixelDecoderRole> pixel_decoder;  // absent: none
  std::shared_ptr<NoiseScheduleRole> noise;

 private:
  torch::Tensor tokens(const torch::Tensor& prompt);
  ModelConfig cfg_;
  std::shared_ptr<PromptFeatureCache> prompt_cache_;
};
TORCH_MODULE(DiffusionUavLoc);

}  // namespace dul
