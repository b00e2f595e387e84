// The options and schemas of modules/prompt_encoder.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "modules/component_options.h"

namespace dul {

struct PromptEncoderOptions : ComponentCommon {
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
  }
};

inline const PluginSchema<PromptEncoderOptions> kPromptEncoderSchema(
    "module", "prompt_encoder", "ResNet-18 of the visual prompt (torchvision names), frozen by default");

}  // namespace dul
