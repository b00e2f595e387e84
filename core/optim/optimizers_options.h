// The options and schemas of core/optim/optimizers.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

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

inline const PluginSchema<AdamOptions> kAdamSchema("optimizer", "adam", "Adam (Kingma & Ba), L2 weight decay");
inline const PluginSchema<AdamWOptions> kAdamWSchema("optimizer", "adamw", "AdamW: Adam with decoupled weight decay");
inline const PluginSchema<SgdOptions> kSgdSchema("optimizer", "sgd", "stochastic gradient descent with momentum");

}  // namespace dul
