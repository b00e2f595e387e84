// The options and schemas of priors/geometry_prior.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

struct GeometryPriorOptions {
  std::string work_root;  // render-dataset's work folder
  int fill_px = 2;        // close z-buffer gaps up to this size
  template <class V>
  void visit(V& v) {
    v("work_root", work_root, "dul render-dataset's work folder (run with --keep-geometry)");
    v("fill_px", fill_px, "close gaps of the projected depth up to this size (px)");
  }
  void validate() const { require(!work_root.empty(), "work_root", "must name render-dataset's work folder"); }
};

inline const PluginSchema<GeometryPriorOptions> kGeometrySchema(
    "prior", "geometry", "depth projected from the stage-1 reconstruction (dul render-dataset --keep-geometry)");

}  // namespace dul
