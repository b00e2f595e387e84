// The options and schemas of priors/segment_classical.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

struct SegmentOptions {
  double sigma = 0.8;                // Gaussian smoothing of the graph method
  double k = 300;                    // larger k: larger regions
  double min_size_fraction = 0.002;  // regions smaller than this fraction of the image merge
  int max_side = 512;                // segment a downscaled copy, then upscale the ids (nearest)
  template <class V>
  void visit(V& v) {
    v("sigma", sigma, "smoothing of the graph-based segmentation");
    v("k", k, "scale of the segmentation: larger gives larger regions");
    v("min_size_fraction", min_size_fraction, "smallest region, as a fraction of the image's pixels");
    v("max_side", max_side, "segment a copy at most this large (px), ids upsampled back");
  }
  void validate() const {
    require(k > 0 && sigma >= 0, "k", "k must be > 0 and sigma >= 0");
    require(max_side >= 32, "max_side", "must be >= 32");
  }
};

inline const PluginSchema<SegmentOptions> kSegmentSchema(
    "prior", "segment_classical", "regions by graph-based segmentation (OpenCV only; weaker than SAM)");

}  // namespace dul
