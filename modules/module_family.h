// The module family: model components as torch modules, built from YAML with a preset
// (`sd15` for the real shapes, `tiny` for tests and the demo) and optional weights.
// Components learn the dimensions that come from other components through the build context
// (e.g. "cross_attention_dim" from the ControlNet for the projector), never from YAML twice.
#pragma once

#include <string>

#include <torch/nn/module.h>

#include "core/config/fields.h"
#include "core/registry.h"

namespace dul {

struct ModuleFamily {
  using Product = torch::nn::Module;
  static constexpr const char* name = "module";
};

enum class Preset { Tiny, Sd15 };
const EnumTable<Preset>& enum_table(Preset);

// Keys most components have.
struct ComponentCommon {
  Preset preset = Preset::Tiny;
  std::string weights;     // safetensors file to load ("" : initialise)
  bool trainable = false;  // whether its parameters train (the defaults follow the method)
  template <class V>
  void visit(V& v) {
    v("preset", preset, "tiny (tests, demo) or sd15 (the real shapes)");
    v("weights", weights, "safetensors file to load; empty initialises the weights");
    v("trainable", trainable, "train this component's parameters");
  }
};

// Whether the module plugin `type` has a `preset` key (the model passes its preset on to those).
bool takes_preset(const std::string& type);

// Freezes or unfreezes every parameter of a module.
void set_trainable(torch::nn::Module& m, bool trainable);

}  // namespace dul
