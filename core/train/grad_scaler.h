// Dynamic loss scaling for fp16 training (LibTorch has no GradScaler): the loss is multiplied
// by `scale` before backward; gradients are unscaled before clipping; a step whose gradients
// hold Inf/NaN is skipped and the scale halved; after `growth_interval` good steps it doubles.
// Disabled (scale 1, never skips) unless fp16 autocast is on.
#pragma once

#include <vector>

#include <torch/types.h>

namespace dul {

class GradScaler {
 public:
  explicit GradScaler(bool enabled, double init_scale = 65536.0, int growth_interval = 2000);
  torch::Tensor scale_loss(const torch::Tensor& loss) const;
  // Unscales in place; returns false when some gradient is not finite.
  bool unscale(const std::vector<torch::Tensor>& params);
  void update(bool found_finite);
  bool enabled() const { return enabled_; }
  double scale() const { return scale_; }
  int good_steps() const { return good_; }
  void restore(double scale, int good_steps) {
    scale_ = scale;
    good_ = good_steps;
  }

 private:
  bool enabled_;
  double scale_;
  int growth_interval_;
  int good_ = 0;
};

}  // namespace dul
