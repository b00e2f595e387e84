// The options and schemas of modules/vae.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "modules/component_options.h"

namespace dul {

struct VaeOptions : ComponentCommon {
  std::vector<int64_t> block_out;  // empty: the preset's
  double scaling_factor = 0;       // 0: the preset's
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("block_out", block_out, "channels per resolution; empty uses the preset's");
    v("scaling_factor", scaling_factor,
      "latent scale for the diffusion path and the descriptors; 0 uses SD 1.5's 0.18215 (a VAE trained here, as the "
      "demo's, brings its own: 1 / std of its latents)");
  }
  void validate() const {
    require(scaling_factor >= 0, "scaling_factor", "must be >= 0 (0: the preset's), got {}", scaling_factor);
  }
};

inline const PluginSchema<VaeOptions> kVaeSchema(
    "module", "vae", "Stable Diffusion's AutoencoderKL (diffusers names; legacy attention names accepted)");

}  // namespace dul
