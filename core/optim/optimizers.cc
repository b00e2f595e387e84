// adam, adamw and sgd: thin, validated wrappers over LibTorch's optimizers, one param group per
// trainable component, each with the codec of its checkpointed state.
#include <memory>
#include <vector>

#include <torch/optim/adam.h>
#include <torch/optim/adamw.h>
#include <torch/optim/sgd.h>

#include "core/optim/optimizer.h"
#include "core/optim/optimizer_state.h"
#include "core/optim/optimizers_options.h"
#include "core/registry/build_context.h"

namespace dul {
namespace {

template <class TorchOptions, class Fill>
std::vector<torch::optim::OptimizerParamGroup> make_groups(BuildContext& ctx, double lr, double wd, Fill fill) {
  const ParamGroups& specs = ctx.need<TrainableGroups>().groups;
  std::vector<torch::optim::OptimizerParamGroup> groups;
  for (const auto& g : specs) {
    auto opts = std::make_unique<TorchOptions>(lr * g.lr_scale);
    fill(*opts);
    opts->weight_decay(g.weight_decay ? wd : 0.0);
    groups.emplace_back(g.params, std::move(opts));
  }
  if (groups.empty()) throw Error("optimizer: no trainable parameters (param_groups is empty)");
  return groups;
}

// Builds the optimizer, then gives each group back the options it was made with. LibTorch 2.16
// merges a group's options with the optimizer's defaults and takes a field that equals the
// options' constructor default as unset: a group whose scaled lr came to exactly 1e-3 (Adam's
// constructor default) ran at the base lr instead (Schedulers.ApplyScalesEachGroupsBaseLr).
template <class Optimizer, class TorchOptions>
std::shared_ptr<torch::optim::Optimizer> make_optimizer(std::vector<torch::optim::OptimizerParamGroup> groups,
                                                        const TorchOptions& defaults) {
  std::vector<std::unique_ptr<torch::optim::OptimizerOptions>> own;
  for (const auto& g : groups) own.push_back(g.options().clone());
  auto opt = std::make_shared<Optimizer>(std::move(groups), defaults);
  auto& made = opt->param_groups();
  for (size_t i = 0; i < made.size() && i < own.size(); ++i) made[i].set_options(std::move(own[i]));
  return opt;
}

std::shared_ptr<torch::optim::Optimizer> make_adam(const AdamOptions& o, BuildContext& ctx) {
  auto groups = make_groups<torch::optim::AdamOptions>(ctx, o.lr, o.weight_decay, [&](auto& t) {
    t.betas({o.betas[0], o.betas[1]}).eps(o.eps).amsgrad(o.amsgrad);
  });
  return make_optimizer<torch::optim::Adam>(std::move(groups), torch::optim::AdamOptions(o.lr));
}

std::shared_ptr<torch::optim::Optimizer> make_adamw(const AdamWOptions& o, BuildContext& ctx) {
  auto groups = make_groups<torch::optim::AdamWOptions>(ctx, o.lr, o.weight_decay, [&](auto& t) {
    t.betas({o.betas[0], o.betas[1]}).eps(o.eps).amsgrad(o.amsgrad);
  });
  return make_optimizer<torch::optim::AdamW>(std::move(groups), torch::optim::AdamWOptions(o.lr));
}

std::shared_ptr<torch::optim::Optimizer> make_sgd(const SgdOptions& o, BuildContext& ctx) {
  auto groups = make_groups<torch::optim::SGDOptions>(
      ctx, o.lr, o.weight_decay, [&](auto& t) { t.momentum(o.momentum).dampening(o.dampening).nesterov(o.nesterov); });
  return make_optimizer<torch::optim::SGD>(std::move(groups), torch::optim::SGDOptions(o.lr));
}

// Adam's and AdamW's state: the step count and the two moments (and AMSGrad's maximum).
template <class ParamState>
OptimizerStateCodec adam_state_codec() {
  OptimizerStateCodec c;
  c.save = [](const torch::optim::OptimizerParamState& any, const auto& put) {
    const auto& s = static_cast<const ParamState&>(any);
    put("step", torch::tensor(s.step(), torch::kInt64));
    put("exp_avg", s.exp_avg());
    put("exp_avg_sq", s.exp_avg_sq());
    if (s.max_exp_avg_sq().defined()) put("max_exp_avg_sq", s.max_exp_avg_sq());
  };
  c.load = [](const ParamStateReader& in) -> std::unique_ptr<torch::optim::OptimizerParamState> {
    if (!in.has("step")) return nullptr;  // never stepped
    auto s = std::make_unique<ParamState>();
    s->step(in.step());
    s->exp_avg(in.need("exp_avg"));
    s->exp_avg_sq(in.need("exp_avg_sq"));
    if (torch::Tensor m = in.get("max_exp_avg_sq"); m.defined()) s->max_exp_avg_sq(m);
    return s;
  };
  c.state_after_first_step = true;
  return c;
}

// SGD's state: the momentum buffer, which exists only with momentum.
OptimizerStateCodec sgd_state_codec() {
  OptimizerStateCodec c;
  c.save = [](const torch::optim::OptimizerParamState& any, const auto& put) {
    const auto& s = static_cast<const torch::optim::SGDParamState&>(any);
    if (s.momentum_buffer().defined()) put("momentum_buffer", s.momentum_buffer());
  };
  c.load = [](const ParamStateReader& in) -> std::unique_ptr<torch::optim::OptimizerParamState> {
    torch::Tensor m = in.get("momentum_buffer");
    if (!m.defined()) return nullptr;
    auto s = std::make_unique<torch::optim::SGDParamState>();
    s->momentum_buffer(m);
    return s;
  };
  return c;
}

const Registration<OptimizerFamily, AdamOptions> kAdam(kAdamSchema, make_adam);
const OptimizerStateRegistration<torch::optim::Adam> kAdamState("adam",
                                                                adam_state_codec<torch::optim::AdamParamState>());
const Registration<OptimizerFamily, AdamWOptions> kAdamW(kAdamWSchema, make_adamw);
const OptimizerStateRegistration<torch::optim::AdamW> kAdamWState("adamw",
                                                                  adam_state_codec<torch::optim::AdamWParamState>());
const Registration<OptimizerFamily, SgdOptions> kSgd(kSgdSchema, make_sgd);
const OptimizerStateRegistration<torch::optim::SGD> kSgdState("sgd", sgd_state_codec());

}  // namespace
}  // namespace dul
