#include "retrieval/baselines.h"

#include <torch/torch.h>

#include "core/error.h"

namespace dul {

namespace {

namespace F = torch::nn::functional;

torch::Tensor area_resize(const torch::Tensor& x, int64_t side) {
  return F::adaptive_avg_pool2d(x, F::AdaptiveAvgPool2dFuncOptions({side, side}));
}

}  // namespace

torch::Tensor RawPixelDescriber::describe(const torch::Tensor& image) const {
  const torch::Tensor d = area_resize(image, side_).flatten(1);
  return centred_ ? d - d.mean(1, true) : d;
}

torch::Tensor RawPixelDescriber::drone(const DroneBatch& b) {
  return describe(in_ == BaselineInput::Prompt ? b.prompt : b.image);
}
torch::Tensor RawPixelDescriber::satellite(const SatelliteBatch& b) { return describe(b.image); }

VaeLatentDescriber::VaeLatentDescriber(DiffusionUavLoc model, int64_t satellite_side, BaselineInput in)
    : model_(std::move(model)), device_(model_->parameters().front().device()), side_(satellite_side), in_(in) {
  model_->eval();
}

torch::Tensor VaeLatentDescriber::encode(const torch::Tensor& image) {
  torch::Tensor x = image.to(device_);
  if (x.size(2) != side_ || x.size(3) != side_)
    x = F::interpolate(x, F::InterpolateFuncOptions()
                              .size(std::vector<int64_t>{side_, side_})
                              .mode(torch::kBilinear)
                              .align_corners(false));
  return model_->satellite_latent(x).flatten(1);
}

torch::Tensor VaeLatentDescriber::satellite(const SatelliteBatch& b) { return encode(b.image); }

torch::Tensor VaeLatentDescriber::drone(const DroneBatch& b) {
  return encode(in_ == BaselineInput::Prompt ? b.prompt : b.image);
}

PromptEncoderProbeDescriber::PromptEncoderProbeDescriber(DiffusionUavLoc model, torch::nn::Conv2d probe, int64_t up,
                                                         int64_t satellite_side)
    : model_(model), probe_(std::move(probe)), up_(up), vae_(model, satellite_side) {
  if (!model_->prompt_encoder) throw Error("prompt encoder baseline: the model has no prompt encoder");
  probe_->eval();
}

torch::Tensor PromptEncoderProbeDescriber::drone(const DroneBatch& b) {
  const torch::Tensor x = b.prompt.to(model_->parameters().front().device());
  return torch::pixel_shuffle(probe_(model_->prompt_encoder->forward(x).spatial), up_).flatten(1);
}

std::vector<SetDescriptors> centre_each_view(std::vector<SetDescriptors> sets) {
  for (SetDescriptors& s : sets)
    for (DescriptorSet* view : {&s.drone, &s.satellite}) {
      const torch::Tensor d = view->descriptors - view->descriptors.mean(0, true);
      view->descriptors = F::normalize(d, F::NormalizeFuncOptions().dim(1));
    }
  return sets;
}

}  // namespace dul
