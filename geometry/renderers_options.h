// The options and schemas of geometry/renderers.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "geometry/ortho_pipeline.h"

namespace dul {

inline const PluginSchema<OrthoOptions> kOrthoSchema(
    "renderer", "ortho_layered",
    "reconstruction, ground plane, layered rasterisation and finishing (falls back to perspective)");
inline const PluginSchema<PerspectiveOptions> kPerspectiveSchema(
    "renderer", "perspective", "orthorectification of the most nadir view through its ground-plane homography");

}  // namespace dul
