// adam, adamw and sgd: thin, validated wrappers over LibTorch's optimizers, one param group per
// trainable component.
#include <torch/optim/adam.h>
#include <torch/optim/adamw.h>
#include <torch/optim/sgd.h>

#include "core/optim/optimizer.h"

namespace dul {
namespace {

struct AdamOptions {
  double lr = 1e-4;
  std::array<double, 2> betas{0.9, 0.999};
  double eps = 1e-8;
  double weight_decay = 0.0;
  bool amsgrad = false;
  template <class V>
  void visit(V& v) {
    v("lr", lr, "base learning rate (each param group scales it by its lr_scale)");
    v("betas", betas, "coefficients of the running averages of the gradient and its square");
    v("eps", eps, "term added to the denominator for numerical stability");
    v("weight_decay", weight_decay, "weight decay (L2 penalty for adam; decoupled for adamw)");
    v("amsgrad", amsgrad, "use the AMSGrad variant");
  }
  void validate() const {
    require(lr > 0, "lr", "must be > 0, got {}", lr);
    require(betas[0] >= 0 && betas[0] < 1 && betas[1] >= 0 && betas[1] < 1, "betas", "must lie in [0, 1)");
    require(eps > 0, "eps", "must be > 0, got {}", eps);
    require(weight_decay >= 0, "weight_decay", "must be >= 0, got {}", weight_decay);
  }
};

struct AdamWOptions : AdamOptions {
  AdamWOptions() { weight_decay = 1e-2; }
};

struct SgdOptions {
  double lr = 1e-3;
  double momentum = 0.9;
  double dampening = 0.0;
  double weight_decay = 0.0;
  bool nesterov = false;
  template <class V>
  void visit(V& v) {
    v("lr", lr, "base learning rate (each param group scales it by its lr_scale)");
    v("momentum", momentum, "momentum factor");
    v("dampening", dampening, "dampening of the momentum");
    v("weight_decay", weight_decay, "L2 penalty");
    v("nesterov", nesterov, "Nesterov momentum (needs momentum > 0 and dampening 0)");
  }
  void validate() const {
    require(lr > 0, "lr", "must be > 0, got {}", lr);
    require(momentum >= 0, "momentum", "must be >= 0, got {}", momentum);
    require(dampening >= 0 && dampening <= 1, "dampening", "must lie in [0, 1], got {}", dampening);
    require(weight_decay >= 0, "weight_decay", "must be >= 0, got {}", weight_decay);
    require(!nesterov || (momentum > 0 && dampening == 0), "nesterov", "needs momentum > 0 and dampening 0");
  }
};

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

const Registration<OptimizerFamily, AdamOptions> kAdam("adam", "Adam (Kingma & Ba), L2 weight decay", make_adam);
const Registration<OptimizerFamily, AdamWOptions> kAdamW("adamw", "AdamW: Adam with decoupled weight decay",
                                                         make_adamw);
const Registration<OptimizerFamily, SgdOptions> kSgd("sgd", "stochastic gradient descent with momentum", make_sgd);

}  // namespace
}  // namespace dul
