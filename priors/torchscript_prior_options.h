// The options and schemas of priors/torchscript_prior.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "priors/depth_normalize.h"

namespace dul {

enum class SemanticOutput { Argmax, Instances };
inline const EnumTable<SemanticOutput>& enum_table(SemanticOutput) {
  static const EnumTable<SemanticOutput> t = {{"argmax", SemanticOutput::Argmax},
                                              {"instances", SemanticOutput::Instances}};
  return t;
}

struct TorchScriptOptions {
  std::string model;                                // exported TorchScript file
  std::array<int, 2> input_size{0, 0};              // H, W; 0, 0: the image's size rounded to size_multiple
  int size_multiple = 14;                           // ViT patch size of Depth-Anything-v2
  std::array<double, 3> mean{0.485, 0.456, 0.406};  // ImageNet
  std::array<double, 3> std{0.229, 0.224, 0.225};
  std::string space = "inverse_depth";  // what a depth model predicts (Depth-Anything: relative disparity)
  DepthNorm normalization = DepthNorm::MinMax;
  SemanticOutput semantic_output = SemanticOutput::Argmax;
  std::string device = "auto";
  template <class V>
  void visit(V& v) {
    v("model", model, "TorchScript file (torch.jit.trace / script of the model)");
    v("input_size", input_size, "[H, W] the model runs at; [0, 0]: the image's size rounded to size_multiple");
    v("size_multiple", size_multiple, "input sides are rounded to a multiple of this (ViT patch size)");
    v("mean", mean, "RGB mean of the input normalisation (on [0, 1])");
    v("std", std, "RGB standard deviation of the input normalisation");
    v("space", space, "depth models: depth or inverse_depth (what the output is affine in)");
    v("normalization", normalization, "depth: min_max or ssi (scale-and-shift invariant)");
    v("semantic_output", semantic_output, "semantic models: argmax of class logits, or instances (mask logits)");
    v("device", device, "auto, cpu, cuda or cuda:N");
  }
  void validate() const {
    require(!model.empty(), "model", "must name a TorchScript file");
    require(space == "depth" || space == "inverse_depth", "space", "must be depth or inverse_depth");
    require(size_multiple >= 1, "size_multiple", "must be >= 1");
  }
};

inline const PluginSchema<TorchScriptOptions> kTorchScriptSchema(
    "prior", "torchscript", "a TorchScript model (e.g. Depth-Anything-v2, SAM) run by LibTorch on CPU or CUDA");

}  // namespace dul
