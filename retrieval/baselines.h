// The baselines the demo (and any user) sets beside the method, each a Describer so that they go
// through the same descriptor loop, flip TTA and metric code as the model:
//   raw_pixels:  the normalised image itself, area-resized to side x side, flattened;
//   vae_latents: the VAE posterior mean of the UAV image, against that of the satellite image,
//                both flattened: the latent space without the diffusion path;
//   either of them from the query's visual prompt instead of its UAV image (BaselineInput::Prompt):
//                stage 1's orthophoto alone against the satellite, the input stage 2 must beat;
//   prompt_encoder_probe: the prompt encoder alone, its feature map through the linear probe it
//                was pre-trained with (prompt -> satellite latent), against the satellite latent;
//   the untrained model is a ModelDescriber of a freshly built model (experiments/inference.h).
// centre_each_view turns any of them into its set-centred variant.
#pragma once

#include <vector>

#include <torch/nn/modules/conv.h>

#include "retrieval/dataset_eval.h"
#include "retrieval/descriptors.h"

namespace dul {

// Which image of a query a baseline describes: the UAV image or the place's visual prompt.
enum class BaselineInput { Uav, Prompt };

class RawPixelDescriber : public Describer {
 public:
  // `centred`: each descriptor minus its own mean before the cosine, so that a global
  // brightness offset between the views (another sensor, another day) costs nothing.
  explicit RawPixelDescriber(int64_t side = 32, BaselineInput in = BaselineInput::Uav, bool centred = false)
      : side_(side), in_(in), centred_(centred) {}
  torch::Tensor drone(const DroneBatch& b) override;
  torch::Tensor satellite(const SatelliteBatch& b) override;
  bool needs_prompt() const override { return in_ == BaselineInput::Prompt; }
  bool drone_reads_prompt_only() const override { return in_ == BaselineInput::Prompt; }

 private:
  torch::Tensor describe(const torch::Tensor& image) const;
  int64_t side_;
  BaselineInput in_;
  bool centred_;
};

class VaeLatentDescriber : public Describer {
 public:
  // `satellite_side`: the satellites' input size; UAV images are resized to it so the latents compare.
  VaeLatentDescriber(DiffusionUavLoc model, int64_t satellite_side, BaselineInput in = BaselineInput::Uav);
  torch::Tensor drone(const DroneBatch& b) override;
  torch::Tensor satellite(const SatelliteBatch& b) override;
  bool needs_prompt() const override { return in_ == BaselineInput::Prompt; }
  bool drone_reads_prompt_only() const override { return in_ == BaselineInput::Prompt; }

 private:
  torch::Tensor encode(const torch::Tensor& image);
  DiffusionUavLoc model_;
  torch::Device device_;
  int64_t side_;
  BaselineInput in_;
};

// The prompt encoder alone: pixel_shuffle(probe(E(prompt).spatial), up) against the satellite's
// VAE latent. `probe` is the 1x1 convolution the encoder was pre-trained with, `up` its shuffle.
class PromptEncoderProbeDescriber : public Describer {
 public:
  PromptEncoderProbeDescriber(DiffusionUavLoc model, torch::nn::Conv2d probe, int64_t up, int64_t satellite_side);
  torch::Tensor drone(const DroneBatch& b) override;
  torch::Tensor satellite(const SatelliteBatch& b) override { return vae_.satellite(b); }
  bool needs_prompt() const override { return true; }
  bool drone_reads_prompt_only() const override { return true; }

 private:
  DiffusionUavLoc model_;
  torch::nn::Conv2d probe_;
  int64_t up_;
  VaeLatentDescriber vae_;
};

// Each view's descriptors minus that view's mean over the set (all drone-side rows, all
// satellites), L2-normalised again: what every orthophoto, or every satellite, has in common
// then counts for nothing. Transductive (it needs the whole gallery), so a baseline only; the
// strongest prompt-only variant an outside check of the demo found (docs/demo-findings.md).
std::vector<SetDescriptors> centre_each_view(std::vector<SetDescriptors> sets);

}  // namespace dul
