// Stand-ins for pretrained weights where none exist (the demo, the tiny preset): the VAE and the
// prompt encoder pre-trained, self-supervised, on a dataset's own training images. Each is a
// task of the generic loop (core/train/loop.h): Adam and the ramp_cosine schedule from the
// registries, the logger and TensorBoard, and a checkpoint every fifth of its steps in
// <out_dir>/<vae|prompt_encoder>-training/, from which an interrupted one resumes bit for bit.
//
// The VAE, in place of Stable Diffusion's.
// Both descriptors live in the VAE's latent space, and the method relies on that space being an
// image-like code (SD's VAE is an autoencoder trained on images). A randomly initialised,
// frozen VAE is a scrambled random feature map instead (its mid-block attention mixes all
// positions), which measured worse than raw pixels for retrieval. So the demo first trains the
// tiny VAE as SD's was (reconstruction + a small KL term), then freezes it as the method does.
//
//   loss = mean |D(z) - x| + kl_weight * mean KL(q(z|x) || N(0, I)),  z ~ q(z|x)
//
// Only the training split's images are used (drone and satellite views of the training places).
// The latent scaling factor is measured afterwards as SD's was: 1 / std of the posterior means.
#pragma once

#include <cstdint>
#include <string>

#include <torch/nn/modules/conv.h>

#include "experiments/experiment_config.h"
#include "experiments/stand_in_weights_options.h"

namespace dul {

struct VaePretrainResult {
  std::string weights;               // safetensors, diffusers names (model.vae.weights)
  double scaling_factor = 0;         // model.vae.scaling_factor
  double l1_first = 0, l1_last = 0;  // reconstruction error (mean over the first / last 10% of steps)
  double seconds = 0;
  bool reused = false;  // the file existed: nothing was trained
};

// Trains cfg.model.vae on cfg.data's training images and writes `out_dir`/vae.safetensors and
// `out_dir`/vae.json (scaling factor, losses, settings). A finished file trained with the same
// settings is reused; other settings train it again.
VaePretrainResult pretrain_vae(const ExperimentConfig& cfg, const VaePretrainOptions& o, const std::string& out_dir);

// The prompt encoder's stand-in for ImageNet weights (cfg's VAE must already be the trained
// one): the ResNet-18 learns to predict VAE(x) from its last feature map through a 1x1 conv
// and a pixel shuffle, on the training places' satellites and prompts under the eight flips
// and rotations; MSE on the scaled latents. The VAE encoder is a local, place-independent
// image -> latent map, so features that carry it generalise beyond the few training places,
// where the retrieval objective alone let the from-scratch encoder memorise them.
// Writes `out_dir`/prompt_encoder.safetensors (torchvision names), the probe (the 1x1 conv) as
// prompt_encoder_probe.safetensors, and prompt_encoder.json.
struct PromptEncoderPretrainResult {
  std::string weights;
  std::string probe;
  double mse_first = 0, mse_last = 0;
  double heldout_mse = 0, heldout_r1 = 0;  // on the evaluation places' prompts (never trained on)
  int64_t heldout_places = 0;
  double seconds = 0;
  bool reused = false;
};
PromptEncoderPretrainResult pretrain_prompt_encoder(const ExperimentConfig& cfg, const PromptEncoderPretrainOptions& o,
                                                    const std::string& out_dir);

// The probe that pretrain_prompt_encoder wrote to `out_dir`, for the prompt-encoder-alone
// baseline: the 1x1 conv (its shape from the file) and the pixel-shuffle factor.
struct PromptEncoderProbe {
  torch::nn::Conv2d conv{nullptr};
  int64_t up = 1;
};
PromptEncoderProbe load_prompt_encoder_probe(const std::string& out_dir, int64_t latent_channels);

}  // namespace dul
