#include "modules/noise_schedule.h"
#include "core/registry/build_context.h"
#include "modules/noise_schedule_options.h"

#include <cmath>

#include <torch/torch.h>

namespace dul {

NoiseScheduleImpl::NoiseScheduleImpl(NoiseScheduleOptions o) : o_(o) {
  const auto T = o_.num_train_timesteps;
  torch::Tensor b = o_.schedule == BetaSchedule::ScaledLinear
                        ? torch::linspace(std::sqrt(o_.beta_start), std::sqrt(o_.beta_end), T, torch::kFloat).pow(2)
                        : torch::linspace(o_.beta_start, o_.beta_end, T, torch::kFloat);
  betas_ = register_buffer("betas", b);
  alphas_cumprod_ = register_buffer("alphas_cumprod", torch::cumprod(1 - b, 0));
}

torch::Tensor NoiseScheduleImpl::add_noise(const torch::Tensor& x0, const torch::Tensor& noise,
                                           const torch::Tensor& t) const {
  torch::Tensor a = alphas_cumprod_.to(x0.device()).index_select(0, t.to(x0.device()).view({-1})).to(x0.dtype());
  while (a.dim() < x0.dim()) a = a.unsqueeze(-1);
  return a.sqrt() * x0 + (1 - a).sqrt() * noise;
}

torch::Tensor NoiseScheduleImpl::sample_t(int64_t batch, torch::Generator& gen) const {
  return at::randint(o_.t_min, o_.t_max + 1, {batch}, gen, torch::TensorOptions().dtype(torch::kLong));
}

namespace {
const Registration<ModuleFamily, NoiseScheduleOptions> kNoise(kNoiseSchema,
                                                              [](const NoiseScheduleOptions& o, BuildContext&) {
                                                                return std::make_shared<NoiseScheduleImpl>(o);
                                                              });
}  // namespace

}  // namespace dul
