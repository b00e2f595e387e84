#include "experiments/loss_inputs.h"

namespace dul {

LossInputs make_loss_inputs(const TrainOutputs& out, const TrainBatch& b, const c10::Device& device) {
  auto on = [&](const torch::Tensor& x) { return x.defined() ? x.to(device) : x; };
  LossInputs in;
  in.pred_image = out.pred_image.defined() ? out.pred_image.to(torch::kFloat) : out.pred_image;
  in.target_image = on(b.satellite.image);
  in.pred_latent = out.pred_latent.to(torch::kFloat);
  in.target_latent = out.target_latent;
  in.priors = on(b.drone.priors);
  in.prior_mask = on(b.drone.prior_mask);
  in.labels = on(b.drone.label);
  return in;
}

}  // namespace dul
