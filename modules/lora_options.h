// The options and schemas of modules/lora.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

struct LoraOptions {
  int64_t rank = 4;
  double alpha = 4.0;
  double dropout = 0.0;
  std::vector<std::string> targets{"to_q", "to_k", "to_v", "to_out.0"};
  std::string weights;  // an adapter file to start from
  template <class V>
  void visit(V& v) {
    v("rank", rank, "adapter rank r");
    v("alpha", alpha, "scale numerator: the update is (alpha / rank) B A");
    v("dropout", dropout, "dropout on the adapter's input");
    v("targets", targets, "layer name suffixes to adapt (Linear or Conv2d)");
    v("weights", weights, "adapter safetensors file (peft names) to load");
  }
  void validate() const {
    require(rank >= 1, "rank", "must be >= 1, got {}", rank);
    require(alpha > 0, "alpha", "must be > 0");
    require(dropout >= 0 && dropout < 1, "dropout", "must lie in [0, 1)");
    require(!targets.empty(), "targets", "must name at least one layer");
  }
};

inline const PluginSchema<LoraOptions> kLoraSchema(
    "module", "lora", "LoRA adapters on the ControlNet's attention projections (peft-style names; merge for export)");

}  // namespace dul
