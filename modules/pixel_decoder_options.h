// The options and schemas of modules/pixel_decoder.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "modules/component_options.h"

namespace dul {

struct PixelDecoderOptions : ComponentCommon {
  int64_t width = 0;  // 0: 128 for sd15, 32 for tiny
  PixelDecoderOptions() { trainable = true; }
  template <class V>
  void visit(V& v) {
    ComponentCommon::visit(v);
    v("width", width, "channels of the skip-fusing stages; 0 uses the preset's (128 sd15, 32 tiny)");
  }
};

inline const PluginSchema<PixelDecoderOptions> kPixelDecoderSchema(
    "module", "pixel_decoder",
    "D_img: U-Net upsampling with ControlNet skips, ConvNeXt, residual and CBAM blocks, tanh (training only)");

}  // namespace dul
