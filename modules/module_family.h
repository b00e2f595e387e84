// The module family: model components as torch modules, built from YAML with a preset
// (`sd15` for the real shapes, `tiny` for tests and the demo) and optional weights.
// Components learn the dimensions that come from other components through the build context
// (e.g. "cross_attention_dim" from the ControlNet for the projector), never from YAML twice.
#pragma once

#include <string>

#include <torch/nn/module.h>

#include "core/config/fields.h"
#include "core/registry/registry.h"
#include "modules/component_options.h"

namespace dul {

struct ModuleFamily {
  using Product = torch::nn::Module;
  static constexpr const char* name = "module";
};

// Whether the module plugin `type` has a `preset` key (the model passes its preset on to those).
bool takes_preset(const std::string& type);

// Freezes or unfreezes every parameter of a module.
void set_trainable(torch::nn::Module& m, bool trainable);

}  // namespace dul
