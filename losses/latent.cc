// latent: alignment of the latent head's prediction z^_s with the satellite's VAE latent mu_s.
//
//   l1:      mean |z^ - mu| over all elements
//   mse:     mean (z^ - mu)^2 over all elements
//   cosine:  1 - mean_b cos(flat(z^_b), flat(mu_b))
//   infonce: in-batch contrastive loss over L2-normalised flattened latents p_i, t_j with
//            logits_ij = <p_i, t_j> / T, L_pt = mean_i -log softmax_j(logits_ij)[i] and
//            L_tp the same over the transposed logits; symmetric: (L_pt + L_tp) / 2, else L_pt.
//            Other samples of the same place (equal labels) are not used as negatives unless
//            mask_same_label is off. T is fixed, or learned as logit_scale = log(1 / T), kept in
//            [min_temperature, max_temperature].
// The default is infonce: on the synthetic ablations (experiments/ablation_synthetic.yaml and
// ablation_fidelity.yaml, the tiny model) it retrieved best (docs/losses.md, docs/paper-fidelity.md).
#include <cmath>
#include <limits>
#include "core/registry/build_context.h"
#include "losses/latent_options.h"

#include <torch/torch.h>

#include "losses/loss.h"

namespace dul {
namespace {

namespace F = torch::nn::functional;

class LatentLoss final : public Loss {
 public:
  explicit LatentLoss(const LatentLossOptions& o) : o_(o) {
    if (o_.kind == LatentKind::InfoNce && o_.learn_temperature)
      logit_scale_ = register_parameter("logit_scale", torch::full({}, std::log(1.0 / o_.temperature)));
  }

  torch::Tensor forward(const LossInputs& in, LogValues& log) override {
    check_latent_pair(in, "latent");
    const auto& pred = in.pred_latent;
    const auto target = in.target_latent.to(pred.device(), pred.scalar_type());
    const int64_t B = pred.size(0);
    if (o_.kind == LatentKind::L1) return (pred - target).abs().mean();
    if (o_.kind == LatentKind::Mse) return (pred - target).pow(2).mean();
    const auto p = F::normalize(pred.reshape({B, -1}), F::NormalizeFuncOptions().dim(1).eps(1e-8));
    const auto t = F::normalize(target.reshape({B, -1}), F::NormalizeFuncOptions().dim(1).eps(1e-8));
    if (o_.kind == LatentKind::Cosine) {
      auto cos = (p * t).sum(1).mean();
      log.emplace_back("latent/cosine", cos.item<double>());
      return 1.0 - cos;
    }
    auto logits = p.mm(t.t()) * scale(pred.device(), pred.scalar_type());
    if (o_.mask_same_label && in.labels.defined() && B > 1) {
      const auto l = in.labels.to(pred.device()).reshape({B});
      const auto eye = torch::eye(B, torch::TensorOptions().dtype(torch::kBool).device(pred.device()));
      const auto same = l.unsqueeze(1).eq(l.unsqueeze(0)).logical_and(eye.logical_not());
      logits = logits.masked_fill(same, -std::numeric_limits<float>::infinity());
    }
    const auto idx = torch::arange(B, torch::TensorOptions().dtype(torch::kLong).device(pred.device()));
    auto loss = F::cross_entropy(logits, idx);
    if (o_.symmetric) loss = 0.5 * (loss + F::cross_entropy(logits.t(), idx));
    log.emplace_back("latent/temperature", 1.0 / scale(pred.device(), pred.scalar_type()).item<double>());
    log.emplace_back("latent/accuracy", logits.argmax(1).eq(idx).to(torch::kDouble).mean().item<double>());
    return loss;
  }

 private:
  // 1 / T: the constant, or the learned logit_scale (clamped back into range when an update
  // left it outside).
  torch::Tensor scale(c10::Device device, c10::ScalarType dtype) {
    if (!logit_scale_.defined())
      return torch::full({}, 1.0 / o_.temperature, torch::TensorOptions().device(device).dtype(dtype));
    const double lo = std::log(1.0 / o_.max_temperature), hi = std::log(1.0 / o_.min_temperature);
    const double v = logit_scale_.item<double>();
    if (v < lo || v > hi) {
      torch::NoGradGuard no_grad;
      logit_scale_.clamp_(lo, hi);
    }
    return logit_scale_.to(device, dtype).exp();
  }

  LatentLossOptions o_;
  torch::Tensor logit_scale_;
};

const Registration<LossFamily, LatentLossOptions> kLatent(kLatentSchema,
                                                          [](const LatentLossOptions& o, BuildContext& ctx) {
                                                            auto l = std::make_shared<LatentLoss>(o);
                                                            l->weight = o.weight;
                                                            l->to(torch::Device(ctx.device));
                                                            return l;
                                                          });

}  // namespace
}  // namespace dul
