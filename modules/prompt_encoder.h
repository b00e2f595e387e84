// The prompt encoder: ResNet-18 with torchvision's parameter names (conv1, bn1, layer1..4, fc),
// so torchvision's weights converted to safetensors load as they are. It encodes the visual
// prompt (a pseudo-satellite orthophoto in [-1, 1], ImageNet-normalised inside) into a global
// feature and its spatial map. Frozen by default; frozen BatchNorms stay in eval mode.
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>

#include "modules/module_family.h"
#include "modules/roles.h"

namespace dul {

class ResNet18Impl : public PromptEncoderRole {
 public:
  // widths: channels of layer1..4 (64, 128, 256, 512 for torchvision's ResNet-18).
  ResNet18Impl(std::vector<int64_t> widths, int64_t classes);
  PromptFeatures forward(const torch::Tensor& image) override;  // image [B, 3, H, W] in [-1, 1]
  torch::Tensor logits(const torch::Tensor& image);             // the classifier, for parity checks
  int64_t feature_dim() const override { return widths_.back(); }
  void train(bool on = true) override;

 private:
  torch::Tensor stem_and_layers(const torch::Tensor& image);
  std::vector<int64_t> widths_;
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  std::vector<torch::nn::Sequential> layers_;
  torch::nn::Linear fc{nullptr};
};
TORCH_MODULE(ResNet18);

}  // namespace dul
