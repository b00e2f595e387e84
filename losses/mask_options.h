// The options and schemas of losses/mask.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "losses/loss_options.h"

namespace dul {

struct MaskLossOptions : LossCommon {
  std::map<std::string, double> masks{{"edge", 1.0}, {"semantic", 1.0}, {"depth", 1.0}};
  double edge_threshold = 0.5;
  int edge_dilation = 2;
  double semantic_tolerance = 1e-3;
  int semantic_dilation = 1;
  double depth_threshold = 0.05;
  int depth_dilation = 1;
  template <class V>
  void visit(V& v) {
    LossCommon::visit(v);
    v("masks", masks, "the masks used and their weights lambda_m: any of edge, semantic, depth");
    v("edge_threshold", edge_threshold, "edge mask: edge channel values above this are edges");
    v("edge_dilation", edge_dilation, "edge mask: dilation radius (px) of the edge band");
    v("semantic_tolerance", semantic_tolerance,
      "semantic mask: neighbours whose values differ by more than this are a boundary");
    v("semantic_dilation", semantic_dilation, "semantic mask: dilation radius (px) of the boundaries");
    v("depth_threshold", depth_threshold,
      "depth mask: gradient magnitude (depth units of [0, 1] per px) above which a discontinuity is marked");
    v("depth_dilation", depth_dilation, "depth mask: dilation radius (px) of the discontinuities");
  }
  void validate() const {
    LossCommon::validate();
    require(!masks.empty(), "masks", "needs at least one of edge, semantic, depth");
    for (const auto& [name, lambda] : masks) {
      require(name == "edge" || name == "semantic" || name == "depth", "masks",
              "unknown mask '{}' (use edge, semantic or depth)", name);
      require(lambda >= 0, "masks", "weight of '{}' must be >= 0, got {}", name, lambda);
    }
    require(edge_dilation >= 0, "edge_dilation", "must be >= 0, got {}", edge_dilation);
    require(semantic_dilation >= 0, "semantic_dilation", "must be >= 0, got {}", semantic_dilation);
    require(depth_dilation >= 0, "depth_dilation", "must be >= 0, got {}", depth_dilation);
    require(semantic_tolerance >= 0, "semantic_tolerance", "must be >= 0, got {}", semantic_tolerance);
    require(depth_threshold >= 0, "depth_threshold", "must be >= 0, got {}", depth_threshold);
    require(edge_threshold >= 0, "edge_threshold", "must be >= 0, got {}", edge_threshold);
  }
};

inline const PluginSchema<MaskLossOptions> kMaskSchema(
    "loss", "mask",
    "L1 inside edge-band, semantic-boundary and depth-discontinuity masks from the priors, normalised by mask area");

}  // namespace dul
