#include "retrieval/turns.h"

#include <torch/torch.h>

namespace dul {

TurnedDescriber::TurnedDescriber(std::shared_ptr<Describer> inner, TurnedInput what, int turns, bool mirrors)
    : inner_(std::move(inner)), what_(what), angles_(turn_angles(turns)), mirrors_(mirrors) {}

torch::Tensor TurnedDescriber::each_variant(const torch::Tensor& image,
                                            const std::function<torch::Tensor(const torch::Tensor&)>& describe) const {
  std::vector<torch::Tensor> v;
  for (int m = 0; m < (mirrors_ ? 2 : 1); ++m) {
    const torch::Tensor base = m ? image.flip({3}) : image;
    for (double a : angles_) v.push_back(describe(turn_images(base, a)));
  }
  return torch::stack(v, 1).flatten(0, 1);  // [B, V, D] -> [B x V, D]
}

torch::Tensor TurnedDescriber::drone(const DroneBatch& b) {
  if (what_ != TurnedInput::Prompt) return inner_->drone(b);
  return each_variant(b.prompt, [&](const torch::Tensor& p) {
    DroneBatch t = b;
    t.prompt = p;
    return inner_->drone(t);
  });
}

torch::Tensor TurnedDescriber::satellite(const SatelliteBatch& b) {
  if (what_ != TurnedInput::Satellite) return inner_->satellite(b);
  return each_variant(b.image, [&](const torch::Tensor& s) {
    SatelliteBatch t = b;
    t.image = s;
    return inner_->satellite(t);
  });
}

}  // namespace dul
