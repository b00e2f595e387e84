// An exponential moving average of the trainable weights (as diffusers' EMAModel keeps for its
// U-Nets): after each optimizer step, shadow = d * shadow + (1 - d) * weight, with
// d = min(decay, (1 + n) / (10 + n)) at the n-th update, so the early shadow follows the weights
// instead of staying at their random start. The trainer checkpoints the shadows as
// `ema.<name>` beside `<name>`; descriptors and bundles take them in place of the raw weights.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <torch/types.h>

#include "core/config/fields.h"
#include "core/train/loop_options.h"

namespace dul {

class WeightAverage {
 public:
  // `weights`: (name, tensor) of what to average; the tensors are read, never written.
  WeightAverage(const std::vector<std::pair<std::string, torch::Tensor>>& weights, EmaOptions o);

  // After the optimizer step that made `step` steps in all.
  void update(int64_t step);
  // The decay the update after `updates` averaged updates uses.
  double decay_at(int64_t updates) const;

  // (`ema.` + name, shadow): what checkpoints save, and what resume writes back into.
  std::vector<std::pair<std::string, torch::Tensor>> named_shadows() const;
  int64_t updates() const { return updates_; }
  // The shadows become copies of the weights again (a resumed run that had no average).
  void restart_from_weights();
  void set_updates(int64_t n) { updates_ = n; }

 private:
  EmaOptions o_;
  std::vector<std::string> names_;
  std::vector<torch::Tensor> weights_, shadows_;
  int64_t updates_ = 0;
};

// The prefix of a shadow's name in a checkpoint.
inline constexpr const char* kEmaPrefix = "ema.";

}  // namespace dul
