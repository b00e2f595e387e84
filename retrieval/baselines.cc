#include "retrieval/baselines.h"

#include <torch/torch.h>

namespace dul {

namespace {

namespace F = torch::nn::functional;

torch::Tensor area_resize(const torch::Tensor& x, int64_t side) {
  return F::adaptive_avg_pool2d(x, F::AdaptiveAvgPool2dFuncOptions({side, side}));
}

}  // namespace

torch::Tensor RawPixelDescriber::drone(const DroneBatch& b) { return area_resize(b.image, side_).flatten(1); }
torch::Tensor RawPixelDescriber::satellite(const SatelliteBatch& b) { return area_resize(b.image, side_).flatten(1); }

VaeLatentDescriber::VaeLatentDescriber(DiffusionUavLoc model, int64_t satellite_side)
    : model_(std::move(model)), device_(model_->parameters().front().device()), side_(satellite_side) {
  model_->eval();
}

torch::Tensor VaeLatentDescriber::encode(const torch::Tensor& image) {
  torch::Tensor x = image.to(device_);
  if (x.size(2) != side_ || x.size(3) != side_)
    x = F::interpolate(x, F::InterpolateFuncOptions().size(std::vector<int64_t>{side_, side_}).mode(torch::kBilinear).align_corners(false));
  return model_->satellite_latent(x).flatten(1);
}

torch::Tensor VaeLatentDescriber::satellite(const SatelliteBatch& b) { return encode(b.image); }

torch::Tensor VaeLatentDescriber::drone(const DroneBatch& b) { return encode(b.image); }

}  // namespace dul
