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
#include "losses/perceptual_options.h"

namespace dul {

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
