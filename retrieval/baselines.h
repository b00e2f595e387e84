// The baselines the demo (and any user) sets beside the method, each a Describer so that they go
// through the same descriptor loop, flip TTA and metric code as the model:
//   raw_pixels:  the normalised image itself, area-resized to side x side, flattened;
//   vae_latents: the VAE posterior mean of the UAV image, against that of the satellite image,
//                both flattened: the latent space without the diffusion path;
//   the untrained model is a ModelDescriber of a freshly built model (experiments/inference.h).
#pragma once

#include "retrieval/descriptors.h"

namespace dul {

class RawPixelDescriber : public Describer {
 public:
  explicit RawPixelDescriber(int64_t side = 32) : side_(side) {}
  torch::Tensor drone(const DroneBatch& b) override;
  torch::Tensor satellite(const SatelliteBatch& b) override;

 private:
  int64_t side_;
};

class VaeLatentDescriber : public Describer {
 public:
  // `satellite_side`: the satellites' input size; UAV images are resized to it so the latents compare.
  VaeLatentDescriber(DiffusionUavLoc model, int64_t satellite_side);
  torch::Tensor drone(const DroneBatch& b) override;
  torch::Tensor satellite(const SatelliteBatch& b) override;

 private:
  torch::Tensor encode(const torch::Tensor& image);
  DiffusionUavLoc model_;
  torch::Device device_;
  int64_t side_;
};

}  // namespace dul
