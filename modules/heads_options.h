// The options and schemas of modules/heads.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "modules/component_options.h"

namespace dul {

enum class ProjectorKind { Mlp, Query, Spatial };
inline const EnumTable<ProjectorKind>& enum_table(ProjectorKind) {
  static const EnumTable<ProjectorKind> t = {
      {"mlp", ProjectorKind::Mlp}, {"query", ProjectorKind::Query}, {"spatial", ProjectorKind::Spatial}};
  return t;
}

struct ProjectorOptions : ComponentCommon {
  ProjectorKind kind = ProjectorKind::Query;
  int64_t tokens = 77;
  int64_t dim = 0;  // 0: the ControlNet's cross-attention width
  int64_t hidden = 256;
  int64_t layers = 2;
  int64_t heads = 8;
  bool positional = true;
  ProjectorOptions() { trainable = true; }
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("kind", kind,
      "mlp (linear layers, reshape, LayerNorm), query (learned queries attending to the feature map) or spatial (one "
      "token per feature-map cell with its position code, plus the global one: h*w + 1 tokens, `tokens` unused)");
    v("tokens", tokens, "N: tokens that replace the text embedding (mlp, query)");
    v("dim", dim, "D: token width; 0 takes the ControlNet's cross_attention_dim");
    v("hidden", hidden, "mlp: hidden width");
    v("layers", layers, "query: cross-attention layers");
    v("heads", heads, "query: attention heads");
    v("positional", positional, "query: add 2-D sinusoidal position codes to the feature map's tokens");
  }
  void validate() const {
    require(tokens >= 1, "tokens", "must be >= 1, got {}", tokens);
    require(dim >= 0, "dim", "must be >= 0 (0: the ControlNet's cross_attention_dim), got {}", dim);
    require(hidden >= 1, "hidden", "must be >= 1, got {}", hidden);
    require(layers >= 1, "layers", "must be >= 1, got {}", layers);
    require(heads >= 1, "heads", "must be >= 1, got {}", heads);
  }
};

struct CondEncoderOptions : ComponentCommon {
  int64_t width = 32;
  int64_t layers = 3;
  // true: each prior also enters as a plane of its presence flag (6 input channels), so that an
  // absent prior is not read as "no edges" or "flat ground"; false: M's 3 channels alone, as
  // Eq. 9-10 write g_theta (an absent prior is then zeros).
  bool presence_planes = true;
  CondEncoderOptions() { trainable = true; }
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("width", width, "channels of the hidden convs");
    v("layers", layers, "hidden 3x3 convs");
    v("presence_planes", presence_planes,
      "also feed each prior's presence flag as a plane (6 input channels; false: the paper's 3, Eq. 9)");
  }
  void validate() const {
    require(width >= 1, "width", "must be >= 1, got {}", width);
    require(layers >= 0, "layers", "must be >= 0, got {}", layers);
  }
};

struct LatentHeadOptions : ComponentCommon {
  int64_t width = 0;  // 0: 256 for sd15, 32 for tiny
  LatentHeadOptions() { trainable = true; }
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("width", width, "channels; 0 uses the preset's (256 sd15, 32 tiny)");
  }
  void validate() const { require(width >= 0, "width", "must be >= 0 (0: the preset's), got {}", width); }
};

inline const PluginSchema<ProjectorOptions> kProjectorSchema(
    "module", "projector", "P_psi: prompt feature -> N x D tokens in place of the text embedding");
inline const PluginSchema<CondEncoderOptions> kCondEncoderSchema(
    "module", "cond_encoder", "g_theta: priors and their mask -> the ControlNet's 3-channel condition");
inline const PluginSchema<LatentHeadOptions> kLatentHeadSchema(
    "module", "latent_head", "R_omega: the ControlNet's mid-block feature -> a latent in the VAE space");

}  // namespace dul
