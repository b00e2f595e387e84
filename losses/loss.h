// The loss family. A training step hands every term the same LossInputs; each term returns a
// scalar. One term may be a combiner (`uncertainty`): it receives the other terms' values and
// returns the total. Without a combiner the trainer sums weight x value.
//
//   losses:
//     perceptual: {weight: 1.0}
//     swt: {levels: 3}
//     latent: {kind: infonce}
//     uncertainty: {}            # learned weights for all the terms above
//                                 # ({terms: [perceptual, swt]}: for those; the rest weight x value)
//
// Terms are torch modules: their learnable parts (SWT level weights, temperatures, the
// uncertainty log-variances) are trained with the model and saved in checkpoints.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <torch/types.h>

#include "core/config/fields.h"
#include "core/registry/registry.h"
#include "losses/loss_options.h"

namespace dul {

struct LossInputs {
  torch::Tensor pred_image;     // [B, 3, H, W] in [-1, 1]: the pixel decoder's prediction (may be undefined)
  torch::Tensor target_image;   // [B, 3, H, W] in [-1, 1]: the satellite image
  torch::Tensor pred_latent;    // [B, 4, h, w]: the latent head's prediction z^_s
  torch::Tensor target_latent;  // [B, 4, h, w]: the satellite's VAE posterior mean mu_s
  torch::Tensor priors;         // [B, 3, H, W] in [0, 1]: edge, semantic, depth of the UAV image
  torch::Tensor prior_mask;     // [B, 3]: 1 where the prior is present
  torch::Tensor labels;         // [B]: place labels
};

// A value for the logger: "swt/level1", "uncertainty/s_perceptual", ...
using LogValues = std::vector<std::pair<std::string, double>>;

class Loss : public torch::nn::Module {
 public:
  // The term's value (a scalar); `log` receives any sub-values worth plotting.
  virtual torch::Tensor forward(const LossInputs& in, LogValues& log) = 0;
  // Combiners only: the total from the named term values.
  virtual bool is_combiner() const { return false; }
  virtual torch::Tensor combine(const std::vector<std::pair<std::string, torch::Tensor>>& terms, LogValues& log);
  // Combiners only: creates the per-term state (learnable parameters) for these term names up
  // front. The trainer calls it with the names of the other terms before it builds the
  // optimizer, so that parameters created here are optimised (and checkpointed) from step one.
  virtual void declare_terms(const std::vector<std::string>& /*names*/) {}
  // Combiners only: whether this term goes through combine(). The others are added to the total
  // as weight x value (the paper weighs its three image terms by uncertainty, not the latent one).
  virtual bool weighs(const std::string& /*term*/) const { return true; }
  // The trainer's multiplier when no combiner is configured.
  double weight = 1.0;
};

struct LossFamily {
  using Product = Loss;
  static constexpr const char* name = "loss";
};

// Image terms: throws Error naming `term` unless pred_image and target_image are defined,
// [B, C, H, W] with equal shapes (and C == `channels` when channels > 0).
void check_image_pair(const LossInputs& in, const char* term, int64_t channels = 0);
// Latent terms: the same for pred_latent and target_latent (any rank >= 2, equal shapes).
void check_latent_pair(const LossInputs& in, const char* term);

}  // namespace dul
