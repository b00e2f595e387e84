// The options and schemas of modules/controlnet.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "modules/component_options.h"

namespace dul {

// Whether controlnet_cond_embedding trains. Its last conv starts at zero (as in diffusers), so a
// frozen embedding that no ControlNet checkpoint filled in passes no condition at all: g_theta's
// priors would never reach the network and g_theta would get no gradient.
enum class CondEmbeddingTraining { Auto, Train, Freeze };
inline const EnumTable<CondEmbeddingTraining>& enum_table(CondEmbeddingTraining) {
  static const EnumTable<CondEmbeddingTraining> t = {{"auto", CondEmbeddingTraining::Auto},
                                                     {"train", CondEmbeddingTraining::Train},
                                                     {"freeze", CondEmbeddingTraining::Freeze}};
  return t;
}
// What Eq. 11's features {f^(k)}, f^(mid) are: the blocks' hidden states before the zero convs
// (hidden), or the zero convs' outputs (residuals), which diffusers' ControlNetModel returns as
// down_block_res_samples and mid_block_res_sample. With a ControlNet built from a UNet the zero
// convs start at zero, so residuals begin as zeros and need the zero convs to train; from a
// ControlNet checkpoint they are its trained outputs.
enum class ControlNetFeatures { Hidden, Residuals };
inline const EnumTable<ControlNetFeatures>& enum_table(ControlNetFeatures) {
  static const EnumTable<ControlNetFeatures> t = {{"hidden", ControlNetFeatures::Hidden},
                                                  {"residuals", ControlNetFeatures::Residuals}};
  return t;
}

struct ControlNetConfig {
  std::vector<int64_t> block_out{320, 640, 1280, 1280};
  std::vector<bool> cross_attention{true, true, true, false};  // CrossAttnDownBlock2D or DownBlock2D
  int64_t layers_per_block = 2;
  int64_t in_channels = 4;
  int64_t conditioning_channels = 3;
  std::vector<int64_t> cond_embedding{16, 32, 96, 256};
  int64_t cross_attention_dim = 768;
  int64_t heads = 8;  // SD 1.5's attention_head_dim = 8 is a head count (diffusers' naming quirk)
  int64_t groups = 32;
  bool query_positions = false;  // position codes on the cross-attention queries (Transformer2D)
  ControlNetFeatures features = ControlNetFeatures::Hidden;
  static ControlNetConfig preset(Preset p);
  int64_t time_embed_dim() const { return block_out[0] * 4; }
  int64_t num_down_residuals() const;
};

inline ControlNetConfig ControlNetConfig::preset(Preset p) {
  ControlNetConfig c;
  if (p == Preset::Tiny) {
    c.block_out = {32, 64, 64};
    c.cross_attention = {true, true, false};
    c.layers_per_block = 1;
    c.cond_embedding = {8, 16, 16, 32};
    c.cross_attention_dim = 64;
    c.heads = 2;
    c.groups = 8;
  }
  return c;
}

inline int64_t ControlNetConfig::num_down_residuals() const {
  int64_t n = 1;
  for (size_t i = 0; i < block_out.size(); ++i) n += layers_per_block + (i + 1 < block_out.size() ? 1 : 0);
  return n;
}

struct ControlNetOptions : ComponentCommon {
  CondEmbeddingTraining cond_embedding = CondEmbeddingTraining::Auto;
  std::string init_from_unet;       // an SD 1.5 UNet checkpoint: copies conv_in, time_embedding, down_blocks, mid_block
  int64_t cross_attention_dim = 0;  // 0: the preset's
  std::vector<int64_t> block_out;   // empty: the preset's
  bool query_positions = false;
  ControlNetFeatures features = ControlNetFeatures::Hidden;
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("features", features,
      "what the heads read (Eq. 11): hidden (the blocks' outputs before the zero convs) or residuals (the zero convs' "
      "outputs, as diffusers' ControlNetModel returns them; from a UNet they start at zero and need the zero convs "
      "trained)");
    v("init_from_unet", init_from_unet,
      "a UNet2DConditionModel safetensors file to initialise from (as diffusers' from_unet)");
    v("cross_attention_dim", cross_attention_dim, "width of the prompt tokens; 0 uses the preset's (768 for sd15)");
    v("block_out", block_out,
      "channels per down block; empty uses the preset's. Every block but the last has cross-attention, as in SD 1.5; "
      "the mid feature lies at 1 / 2^(blocks - 1) of the latent");
    v("query_positions", query_positions,
      "add 2-D position codes to every cross-attention query (parameter-free, not in SD 1.5): the prediction lies in "
      "the satellite's frame, and a query can then look up its own place in the prompt's tokens");
    v("cond_embedding", cond_embedding,
      "train controlnet_cond_embedding: auto (when `weights` gave no ControlNet checkpoint: its zero-initialised "
      "last conv would otherwise block the condition), train, or freeze");
  }
  void validate() const {
    const int64_t groups = ControlNetConfig::preset(preset).groups;
    for (int64_t b : block_out)
      require(b > 0 && b % groups == 0, "block_out",
              "entries must be positive multiples of {} (the group norm's groups), got {}", groups, b);
    require(cross_attention_dim >= 0, "cross_attention_dim", "must be >= 0 (0: the preset's), got {}",
            cross_attention_dim);
    // LoRA adapts the attention only: frozen zero convs that no checkpoint filled in give zeros forever.
    require(features != ControlNetFeatures::Residuals || trainable || !weights.empty(), "features",
            "residuals of a frozen ControlNet need its checkpoint in `weights` (from a UNet its zero convs stay zero); "
            "set weights, trainable: true, or features: hidden");
  }
};

inline const PluginSchema<ControlNetOptions> kControlNetSchema(
    "module", "controlnet", "diffusers' ControlNetModel (SD 1.5 names and shapes), frozen by default");

}  // namespace dul
