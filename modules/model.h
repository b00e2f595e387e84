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
#include "modules/lora.h"
#include "modules/model_options.h"
#include "modules/noise_schedule.h"
#include "modules/pixel_decoder.h"
#include "modules/prompt_encoder.h"
#include "modules/prompt_feature_cache.h"
#include "modules/roles.h"
#include "modules/text_prompt.h"
#include "modules/vae.h"

namespace dul {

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
  std::shared_ptr<TextPromptRole>
      text_prompt;  // set: the text-prompt ablation; prompt_encoder and projector are absent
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
