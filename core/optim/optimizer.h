// The optimizer family. A factory receives the parameter groups the trainer assembled (one per
// trainable component, each with its learning-rate scale) in the build context
// (TrainableGroups), and returns a torch optimizer with one param group per entry; its
// checkpointed state goes through the codec it registers (core/optim/optimizer_state.h).
#pragma once

#include <string>
#include <vector>

#include <torch/optim/optimizer.h>

#include "core/registry/registry.h"

namespace dul {

struct OptimizerFamily {
  using Product = torch::optim::Optimizer;
  static constexpr const char* name = "optimizer";
};

struct ParamGroupSpec {
  std::string name;                   // e.g. "projector"
  std::vector<torch::Tensor> params;  // trainable tensors
  double lr_scale = 1.0;              // multiplies the optimizer's lr
  bool weight_decay = true;           // false for norms and biases when configured so
};

using ParamGroups = std::vector<ParamGroupSpec>;

// The trainer's provision to every optimizer (core/registry/build_context.h).
struct TrainableGroups {
  static constexpr const char* what = "the trainer's parameter groups";
  static constexpr bool from_host = true;
  ParamGroups groups;
};

}  // namespace dul
