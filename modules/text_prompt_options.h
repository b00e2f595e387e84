// The options and schemas of modules/text_prompt.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "modules/component_options.h"

namespace dul {

struct TextPromptOptions : ComponentCommon {
  int64_t tokens = 77;
  int64_t dim = 0;  // 0: the ControlNet's cross_attention_dim
  bool adapter = true;
  TextPromptOptions() { trainable = true; }
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("tokens", tokens, "tokens per prompt (CLIP: 77)");
    v("dim", dim, "token width; 0 uses the ControlNet's cross_attention_dim (768 for sd15)");
    v("adapter", adapter, "a trainable D x D linear map on the tokens, initialised to the identity");
  }
  void validate() const {
    require(tokens >= 1, "tokens", "must be >= 1, got {}", tokens);
    require(dim >= 0, "dim", "must be >= 0 (0: the ControlNet's cross_attention_dim), got {}", dim);
  }
};

inline const PluginSchema<TextPromptOptions> kTextPromptSchema(
    "module", "text_prompt",
    "CLIP text tokens (read by the dataset from data.text_prompts) in place of the visual prompt");

}  // namespace dul
