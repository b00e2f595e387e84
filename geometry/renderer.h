// The renderer family: one place's UAV images in, its pseudo-satellite orthophoto (the visual
// prompt) out, with a sidecar that records the path taken and why, the plane, the resolution,
// point counts, the hole fraction and the timings of each step.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "core/registry/registry.h"

namespace dul {

struct RenderInput {
  std::vector<std::string> images;      // the place's UAV images
  std::string work_dir;                 // COLMAP workspace and debug output
  std::string cloud_path;               // a coloured PLY to render instead of reconstructing
  std::string poses_dir;                // a COLMAP model of known poses instead of running COLMAP
  std::vector<std::string> depth_maps;  // per image: a 16-bit depth PNG ("" = none), for depth fusion
  double depth_png_scale_m = 0;         // > 0: the depth PNGs are metric (metres per unit); 0: relative priors
  // With depth_png_scale_m > 0: the poses and the depth are in a reconstruction's own units (a
  // dense reconstruction's depth maps), not metres: fused as they are, then scaled to metres by
  // the assumed altitude as a COLMAP model is.
  bool depth_in_model_units = false;
  bool debug = false;  // write layer images and the cloud into work_dir
};

struct RenderResult {
  cv::Mat image;  // BGR, output_size x output_size
  nlohmann::json sidecar;
  std::map<std::string, cv::Mat> debug;
  PointCloud cloud;     // the cloud that was rendered (empty on the fallback path)
  colmap::Model poses;  // the cameras, in the cloud's frame (when known)
  // render.per_image: one prompt per UAV image, by the image's file name (docs/stage1.md,
  // "One prompt per image"); empty otherwise.
  std::map<std::string, cv::Mat> per_image;
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual RenderResult render(const RenderInput& in) = 0;
};

struct RendererFamily {
  using Product = Renderer;
  static constexpr const char* name = "renderer";
};

}  // namespace dul
