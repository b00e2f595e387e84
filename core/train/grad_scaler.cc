#include "core/train/grad_scaler.h"

#include <torch/torch.h>

namespace dul {

GradScaler::GradScaler(bool enabled, double init_scale, int growth_interval)
    : enabled_(enabled), scale_(enabled ? init_scale : 1.0), growth_interval_(growth_interval) {}

torch::Tensor GradScaler::scale_loss(const torch::Tensor& loss) const { return enabled_ ? loss * scale_ : loss; }

bool GradScaler::unscale(const std::vector<torch::Tensor>& params) {
  bool finite = true;
  torch::NoGradGuard ng;
  for (const auto& p : params) {
    if (!p.grad().defined()) continue;
    if (enabled_) p.mutable_grad().mul_(1.0 / scale_);
    if (!torch::isfinite(p.grad()).all().item<bool>()) finite = false;
  }
  return finite;
}

void GradScaler::update(bool finite) {
  if (!enabled_) return;
  if (!finite) {
    scale_ *= 0.5;
    good_ = 0;
  } else if (++good_ >= growth_interval_) {
    scale_ *= 2.0;
    good_ = 0;
  }
}

}  // namespace dul
