// perceptual: L1 between frozen VGG-16 feature maps of the predicted and the target image.
//
// The network is torchvision's vgg16().features with its exact parameter names
// (features.0.weight, features.0.bias, ..., convs at 0, 2, 5, 7, 10, 12, 14, 17, 19, 21, 24, 26,
// 28), built only up to the deepest layer the config asks for, so torchvision's ImageNet weights
// converted to safetensors load by name (see docs/losses.md). ReLUs are not in-place here, so a
// conv tap sees the conv's output, not the ReLU's.
#pragma once

#include <string>
#include <vector>

#include <torch/nn/modules/container/sequential.h>

#include "losses/loss.h"

namespace dul {

struct PerceptualOptions : LossCommon {
  std::string weights;  // safetensors with features.N.{weight,bias}; empty: random init (warned)
  std::vector<std::string> layers{"relu1_2", "relu2_2", "relu3_3", "relu4_3"};
  std::vector<double> layer_weights;  // empty: 1 per layer
  bool imagenet_normalize = true;
  template <class V>
  void visit(V& v) {
    LossCommon::visit(v);
    v("weights", weights, "safetensors file with torchvision's VGG-16 features.N.weight / features.N.bias (a leading 'module.' or 'vgg.' is stripped); empty: random weights, with a warning");
    v("layers", layers, "feature taps by name: convX_Y, reluX_Y (X 1-5) or poolX");
    v("layer_weights", layer_weights, "one weight per layer ([]: 1 each)");
    v("imagenet_normalize", imagenet_normalize, "map [-1, 1] inputs to ImageNet statistics: ((x + 1) / 2 - mean) / std");
  }
  void validate() const;
};

class PerceptualLoss final : public Loss {
 public:
  explicit PerceptualLoss(const PerceptualOptions& o);

  // Copies features.* tensors from a safetensors file into the network. Throws FormatError naming
  // the file and the key when a tensor is missing or has the wrong shape.
  void load_weights(const std::string& path);
  // The configured taps of x ([B, 3, H, W] in [-1, 1]), in the order of `layer_names()`.
  std::vector<torch::Tensor> features(const torch::Tensor& x);
  const std::vector<std::string>& layer_names() const { return o_.layers; }
  // The index in features of a tap name ("relu1_2" -> 3); throws Error for an unknown name.
  static int layer_index(const std::string& name);

  torch::Tensor forward(const LossInputs& in, LogValues& log) override;

 private:
  PerceptualOptions o_;
  std::vector<int> taps_;
  torch::nn::Sequential features_{nullptr};
};

}  // namespace dul
