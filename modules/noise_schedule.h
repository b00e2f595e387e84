// The DDPM noise schedule of Stable Diffusion: scaled_linear betas from 0.00085 to 0.012 over
// 1000 steps (betas = linspace(sqrt(start), sqrt(end), T)^2), alphas_cumprod, add_noise
// (sqrt(a_t) x0 + sqrt(1 - a_t) noise), a training range of t and the fixed t* of inference.
#pragma once

#include <torch/nn/module.h>
#include <torch/types.h>

#include "modules/module_family.h"
#include "modules/noise_schedule_options.h"
#include "modules/roles.h"

namespace dul {

class NoiseScheduleImpl : public NoiseScheduleRole {
 public:
  explicit NoiseScheduleImpl(NoiseScheduleOptions o);
  torch::Tensor add_noise(const torch::Tensor& x0, const torch::Tensor& noise, const torch::Tensor& t) const override;
  torch::Tensor sample_t(int64_t batch, torch::Generator& gen) const override;  // int64 [batch]
  const torch::Tensor& betas() const { return betas_; }
  const torch::Tensor& alphas_cumprod() const { return alphas_cumprod_; }
  const NoiseScheduleOptions& options() const override { return o_; }

 private:
  NoiseScheduleOptions o_;
  torch::Tensor betas_, alphas_cumprod_;
};
TORCH_MODULE(NoiseSchedule);

}  // namespace dul
