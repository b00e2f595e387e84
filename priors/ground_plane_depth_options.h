// The options and schemas of priors/ground_plane_depth.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

struct GroundPlaneDepthOptions {
  double pitch_deg = 45;
  double fov_deg = 60;
  template <class V>
  void visit(V& v) {
    v("pitch_deg", pitch_deg, "camera pitch below the horizon, when the image has no sidecar (deg)");
    v("fov_deg", fov_deg, "horizontal field of view, when the image has no sidecar (deg)");
  }
  void validate() const {
    require(pitch_deg > 0 && pitch_deg <= 90, "pitch_deg", "must lie in (0, 90]");
    require(fov_deg > 1 && fov_deg < 170, "fov_deg", "must lie in (1, 170)");
  }
};

inline const PluginSchema<GroundPlaneDepthOptions> kGroundPlaneSchema(
    "prior", "ground_plane", "depth of a flat ground under the view's pitch (no model file; weak)");

}  // namespace dul
