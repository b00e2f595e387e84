// mask: L1 of the image error inside structure masks derived from the UAV image's priors,
//
//   L = sum_m lambda_m * sum_(b,c,y,x) |pred - target| * S_m / (C * sum_(b,y,x) S_m)
//
// i.e. each mask's term is the mean absolute error over the pixels it marks, pooled over the
// batch (0 when no pixel of the batch is marked). Masks are binary and carry no gradient:
// - edge:     the edge channel above `edge_threshold`, dilated by `edge_dilation` px (a band);
// - semantic: pixels whose semantic value differs (by more than `semantic_tolerance`) from their
//             right or lower neighbour, both pixels of the pair, dilated by `semantic_dilation`;
// - depth:    pixels where the forward-difference gradient magnitude of the depth channel exceeds
//             `depth_threshold`, between valid (non-zero) depths only, dilated by `depth_dilation`.
// A mask of a sample whose prior is absent (prior_mask 0) is zero. Masks are computed at the
// priors' resolution and brought to the image's size by max pooling (downscaling, so thin masks
// survive) or nearest-neighbour upsampling.
#include <map>
#include "core/registry/build_context.h"
#include "losses/mask_options.h"

#include <torch/torch.h>

#include "core/error.h"
#include "core/io/tensor_io.h"
#include "core/prior_kinds.h"
#include "losses/loss.h"

namespace dul {
namespace {

namespace F = torch::nn::functional;

torch::Tensor dilate(const torch::Tensor& m, int r) {
  if (r <= 0) return m;
  return F::max_pool2d(m, F::MaxPool2dFuncOptions(2 * r + 1).stride(1).padding(r));
}

// Pair indicators dx [B, 1, H, W-1] (x, x+1) and dy [B, 1, H-1, W] (y, y+1) -> [B, 1, H, W]
// marking both pixels of every marked pair.
torch::Tensor mark_pairs(const torch::Tensor& dx, const torch::Tensor& dy) {
  auto x = torch::maximum(torch::constant_pad_nd(dx, {0, 1, 0, 0}), torch::constant_pad_nd(dx, {1, 0, 0, 0}));
  auto y = torch::maximum(torch::constant_pad_nd(dy, {0, 0, 0, 1}), torch::constant_pad_nd(dy, {0, 0, 1, 0}));
  return torch::maximum(x, y);
}

class MaskLoss final : public Loss {
 public:
  explicit MaskLoss(const MaskLossOptions& o) : o_(o) {}

  // The binary mask `name` ([B, 1, H, W], float) from priors [B, 3, H, W].
  torch::Tensor mask(const std::string& name, const torch::Tensor& priors) const {
    if (name == "edge")
      return dilate((priors.narrow(1, kPriorEdge, 1) > o_.edge_threshold).to(priors.dtype()), o_.edge_dilation);
    if (name == "semantic") {
      const auto s = priors.narrow(1, kPriorSemantic, 1);
      auto dx =
          ((s.narrow(3, 1, s.size(3) - 1) - s.narrow(3, 0, s.size(3) - 1)).abs() > o_.semantic_tolerance).to(s.dtype());
      auto dy =
          ((s.narrow(2, 1, s.size(2) - 1) - s.narrow(2, 0, s.size(2) - 1)).abs() > o_.semantic_tolerance).to(s.dtype());
      return dilate(mark_pairs(dx, dy), o_.semantic_dilation);
    }
    // depth: 0 is "no depth" in the prior files, so pairs touching it are no discontinuity.
    const auto d = priors.narrow(1, kPriorDepth, 1);
    const auto valid = (d > 0).to(d.dtype());
    auto gx = (d.narrow(3, 1, d.size(3) - 1) - d.narrow(3, 0, d.size(3) - 1)) * valid.narrow(3, 1, d.size(3) - 1) *
              valid.narrow(3, 0, d.size(3) - 1);
    auto gy = (d.narrow(2, 1, d.size(2) - 1) - d.narrow(2, 0, d.size(2) - 1)) * valid.narrow(2, 1, d.size(2) - 1) *
              valid.narrow(2, 0, d.size(2) - 1);
    gx = torch::constant_pad_nd(gx, {0, 1, 0, 0});
    gy = torch::constant_pad_nd(gy, {0, 0, 0, 1});
    auto m = ((gx * gx + gy * gy).sqrt() > o_.depth_threshold).to(d.dtype());
    return dilate(m, o_.depth_dilation);
  }

  torch::Tensor forward(const LossInputs& in, LogValues& log) override {
    check_image_pair(in, "mask");
    if (!in.priors.defined()) throw Error("loss 'mask' needs the priors of the UAV image");
    if (in.priors.dim() != 4 || in.priors.size(1) != 3 || in.priors.size(0) != in.pred_image.size(0))
      throw Error("loss 'mask': priors must be [B, 3, H, W] with B = " + std::to_string(in.pred_image.size(0)) +
                  ", got " + shape_string(in.priors.sizes()));
    const int64_t B = in.pred_image.size(0), C = in.pred_image.size(1), H = in.pred_image.size(2),
                  W = in.pred_image.size(3);
    const auto err = (in.pred_image - in.target_image).abs();
    torch::Tensor total = torch::zeros({}, err.options());
    for (const auto& [name, lambda] : o_.masks) {
      torch::Tensor s;
      {
        torch::NoGradGuard no_grad;
        const auto priors = in.priors.to(err.device(), err.scalar_type());
        s = mask(name, priors);
        const int k = name == "edge" ? kPriorEdge : name == "semantic" ? kPriorSemantic : kPriorDepth;
        if (in.prior_mask.defined())
          s = s * in.prior_mask.select(1, k).to(s.device(), s.scalar_type()).view({B, 1, 1, 1});
        if (s.size(2) != H || s.size(3) != W) {
          if (s.size(2) >= H && s.size(3) >= W)
            s = F::adaptive_max_pool2d(s, F::AdaptiveMaxPool2dFuncOptions({H, W}));
          else
            s = F::interpolate(s, F::InterpolateFuncOptions().size(std::vector<int64_t>{H, W}).mode(torch::kNearest));
        }
      }
      const auto area = s.sum();
      auto term = (err * s).sum() / (area * static_cast<double>(C)).clamp_min(1.0);
      total = total + lambda * term;
      log.emplace_back("mask/" + name, term.item<double>());
      log.emplace_back("mask/" + name + "_area", area.item<double>() / static_cast<double>(B * H * W));
    }
    return total;
  }

 private:
  MaskLossOptions o_;
};

const Registration<LossFamily, MaskLossOptions> kMask(kMaskSchema, [](const MaskLossOptions& o, BuildContext&) {
  auto l = std::make_shared<MaskLoss>(o);
  l->weight = o.weight;
  return l;
});

}  // namespace
}  // namespace dul
