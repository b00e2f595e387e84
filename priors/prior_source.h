// The prior family: sources of the structural priors M = [edges, semantic mask, relative depth]
// that condition the model on each UAV image. A config picks one source per prior:
//
//   priors:
//     edge:     {type: canny}
//     semantic: {type: segment_classical}        # or torchscript (SAM), import, ground_truth
//     depth:    {type: torchscript, model: depth_anything_v2_vits.pt}
//
// The factory learns which prior it is to produce from the build context (PriorKindWanted:
// 0 edge, 1 semantic, 2 depth) and refuses kinds it cannot make. A source returns nothing for an
// image it cannot serve (no geometry there, a model failure): no file is written, and the
// loader masks that prior out.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/prior_kinds.h"
#include "core/registry/registry.h"

namespace dul {

struct PriorInput {
  std::string image;  // path of the UAV image
  std::string rel;    // its path relative to the dataset root (or the input folder)
  cv::Mat bgr;        // the decoded image
  std::string root;   // dataset root ("" for a loose folder)
  std::string place;  // place folder name ("" when unknown)
  int altitude = 0;   // SUES-200 altitude folder, 0 otherwise
};

struct PriorMap {
  cv::Mat map;          // edge: CV_8U 0/255; semantic: CV_8U or CV_16U ids (0: no region);
                        // depth: CV_16U normalised relative depth, 0 where invalid
  nlohmann::json meta;  // written beside the map as <stem>.<kind>.json when not empty
};

class PriorSource {
 public:
  virtual ~PriorSource() = default;
  virtual std::optional<PriorMap> compute(const PriorInput& in) = 0;
};

// The priors run's provision to every prior source (core/registry/build_context.h).
struct PriorKindWanted {
  static constexpr const char* what = "the prior kind to produce";
  static constexpr bool from_host = true;
  int kind = 0;
};

struct PriorFamily {
  using Product = PriorSource;
  static constexpr const char* name = "prior";
};

// The kind a factory is asked for; throws ConfigError-like Error when `allowed` lacks it.
int prior_kind(const BuildContext& ctx, const std::string& plugin, std::initializer_list<int> allowed);

}  // namespace dul
