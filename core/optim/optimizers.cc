// adam, adamw and sgd: thin, validated wrappers over LibTorch's optimizers, one param group per
// trainable component.
#include <torch/optim/adam.h>
#include "core/build_context.h"
#include "core/optim/optimizers_options.h"
#include <torch/optim/adamw.h>
#include <torch/optim/sgd.h>

#include "core/optim/optimizer.h"

namespace dul {
namespace {

template <class TorchOptions, class Fill>
std::vector<torch::optim::OptimizerParamGroup> make_groups(BuildContext& ctx, double lr, double wd, Fill fill) {
  auto& specs = ctx.get<ParamGroups>("param_groups");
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

std::shared_ptr<torch::optim::Optimizer> make_adam(const AdamOptions& o, BuildContext& ctx) {
  auto groups = make_groups<torch::optim::AdamOptions>(ctx, o.lr, o.weight_decay, [&](auto& t) {
    t.betas({o.betas[0], o.betas[1]}).eps(o.eps).amsgrad(o.amsgrad);
  });
  return std::make_shared<torch::optim::Adam>(std::move(groups), torch::optim::AdamOptions(o.lr));
}

std::shared_ptr<torch::optim::Optimizer> make_adamw(const AdamWOptions& o, BuildContext& ctx) {
  auto groups = make_groups<torch::optim::AdamWOptions>(ctx, o.lr, o.weight_decay, [&](auto& t) {
    t.betas({o.betas[0], o.betas[1]}).eps(o.eps).amsgrad(o.amsgrad);
  });
  return std::make_shared<torch::optim::AdamW>(std::move(groups), torch::optim::AdamWOptions(o.lr));
}

std::shared_ptr<torch::optim::Optimizer> make_sgd(const SgdOptions& o, BuildContext& ctx) {
  auto groups = make_groups<torch::optim::SGDOptions>(ctx, o.lr, o.weight_decay, [&](auto& t) {
    t.momentum(o.momentum).dampening(o.dampening).nesterov(o.nesterov);
  });
  return std::make_shared<torch::optim::SGD>(std::move(groups), torch::optim::SGDOptions(o.lr));
}

const Registration<OptimizerFamily, AdamOptions> kAdam(kAdamSchema, make_adam);
const Registration<OptimizerFamily, AdamWOptions> kAdamW(kAdamWSchema, make_adamw);
const Registration<OptimizerFamily, SgdOptions> kSgd(kSgdSchema, make_sgd);

}  // namespace
}  // namespace dul
