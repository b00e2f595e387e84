// The options and schemas of losses/perceptual.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "losses/loss_options.h"

namespace dul {

// torchvision's vgg16 "D" configuration: convs per block.
inline constexpr int kVgg16Convs[5] = {2, 2, 3, 3, 3};

// Tap name -> index in features: conv1_1 = 0, relu1_1 = 1, ..., pool1 = 4, ..., pool5 = 30.
inline const std::map<std::string, int>& vgg16_tap_table() {
  static const std::map<std::string, int> t = [] {
    std::map<std::string, int> m;
    int idx = 0;
    for (int b = 0; b < 5; ++b) {
      for (int k = 0; k < kVgg16Convs[b]; ++k) {
        m[fmt::format("conv{}_{}", b + 1, k + 1)] = idx++;
        m[fmt::format("relu{}_{}", b + 1, k + 1)] = idx++;
      }
      m[fmt::format("pool{}", b + 1)] = idx++;
    }
    return m;
  }();
  return t;
}

struct PerceptualOptions : LossCommon {
  std::string weights;  // safetensors with features.N.{weight,bias}; empty: random init (warned)
  std::vector<std::string> layers{"relu1_2", "relu2_2", "relu3_3", "relu4_3"};
  std::vector<double> layer_weights;  // empty: 1 per layer
  bool imagenet_normalize = true;
  template <class V>
  void visit(V& v) {
    LossCommon::visit(v);
    v("weights", weights,
      "safetensors file with torchvision's VGG-16 features.N.weight / features.N.bias (a leading 'module.' or 'vgg.' "
      "is stripped); empty: random weights, with a warning");
    v("layers", layers, "feature taps by name: convX_Y, reluX_Y (X 1-5) or poolX");
    v("layer_weights", layer_weights, "one weight per layer ([]: 1 each)");
    v("imagenet_normalize", imagenet_normalize,
      "map [-1, 1] inputs to ImageNet statistics: ((x + 1) / 2 - mean) / std");
  }
  void validate() const;
};

inline void PerceptualOptions::validate() const {
  LossCommon::validate();
  require(!layers.empty(), "layers", "needs at least one layer");
  for (const auto& l : layers)
    require(vgg16_tap_table().count(l) != 0, "layers", "unknown VGG-16 layer '{}' (use convX_Y, reluX_Y or poolX)", l);
  require(layer_weights.empty() || layer_weights.size() == layers.size(), "layer_weights",
          "needs one weight per layer ({}), got {}", layers.size(), layer_weights.size());
  for (double w : layer_weights) require(w >= 0, "layer_weights", "weights must be >= 0, got {}", w);
}

inline const PluginSchema<PerceptualOptions> kPerceptualSchema(
    "loss", "perceptual",
    "L1 between frozen VGG-16 feature maps (torchvision names; ImageNet-normalised [-1, 1] inputs)");

}  // namespace dul
