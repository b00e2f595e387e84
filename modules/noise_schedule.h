// The DDPM noise schedule of Stable Diffusion: scaled_linear betas from 0.00085 to 0.012 over
// 1000 steps (betas = linspace(sqrt(start), sqrt(end), T)^2), alphas_cumprod, add_noise
// (sqrt(a_t) x0 + sqrt(1 - a_t) noise), a training range of t and the fixed t* of inference.
#pragma once

#include <torch/nn/module.h>
#include <torch/types.h>

#include "modules/module_family.h"
#include "modules/roles.h"

namespace dul {

enum class BetaSchedule { ScaledLinear, Linear };
const EnumTable<BetaSchedule>& enum_table(BetaSchedule);

struct NoiseScheduleOptions {
  int64_t num_train_timesteps = 1000;
  double beta_start = 0.00085, beta_end = 0.012;
  BetaSchedule schedule = BetaSchedule::ScaledLinear;
  int64_t t_min = 0, t_max = 999;  // training draws t uniformly in [t_min, t_max] per sample
  int64_t t_star = 200;            // inference (descriptors); chosen on validation by dul select-t
  template <class V>
  void visit(V& v) {
    v("num_train_timesteps", num_train_timesteps, "T of the DDPM schedule");
    v("beta_start", beta_start, "first beta");
    v("beta_end", beta_end, "last beta");
    v("schedule", schedule, "scaled_linear (Stable Diffusion) or linear");
    v("t_min", t_min, "training: smallest noise step drawn");
    v("t_max", t_max, "training: largest noise step drawn");
    v("t_star", t_star, "inference: the fixed noise step of the query descriptors");
  }
  void validate() const;
};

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
