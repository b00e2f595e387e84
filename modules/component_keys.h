// Building one component alone for `dul weights keys` / `dul weights check`: with the module
// plugins that provide what it needs (their Wiring, core/registry/build_context.h) built first, so the
// ControlNet comes before the pixel decoder and the LoRA adapters without a list saying so.
#pragma once

#include <memory>
#include <string>

#include <torch/nn/module.h>

#include "core/io/tensor_io.h"
#include "modules/module_family.h"

namespace dul {

// The component `name` (a module plugin) at `preset`, with default options.
std::shared_ptr<torch::nn::Module> build_component_alone(const std::string& name, Preset preset);
// Its tensors with the names its checkpoints use (peft names for lora).
NamedTensors component_tensors(const std::string& name, const torch::nn::Module& m);

}  // namespace dul
