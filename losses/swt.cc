// swt: L1 between the stationary wavelet transforms' detail bands (LH, HL, HH) of the predicted
// and the target image, per level, weighted by a preset list or by learned positive weights.
//
//   L = sum_j w_j * (mean|dLH_j| + mean|dHL_j| + mean|dHH_j|) / 3,   d = swt2(pred) - swt2(target)
//
// The transform is linear, so the bands of the difference are computed once: swt2(pred - target).
// Transform conventions (filters, periodic boundaries, band names): losses/swt.h.
#include "losses/swt.h"
#include "core/registry/build_context.h"
#include "losses/swt_options.h"

#include <cmath>

#include <fmt/format.h>
#include <torch/torch.h>

#include "losses/loss.h"

namespace dul {

const WaveletFilters& wavelet_filters(Wavelet w) {
  static const WaveletFilters haar = [] {
    const double s = 1.0 / std::sqrt(2.0);
    return WaveletFilters{{s, s}, {s, -s}};
  }();
  static const WaveletFilters db2 = [] {
    const double r3 = std::sqrt(3.0), n = 4.0 * std::sqrt(2.0);
    std::vector<double> lo = {(1 + r3) / n, (3 + r3) / n, (3 - r3) / n, (1 - r3) / n};
    std::vector<double> hi(lo.size());
    for (size_t k = 0; k < lo.size(); ++k) hi[k] = (k % 2 ? -1.0 : 1.0) * lo[lo.size() - 1 - k];
    return WaveletFilters{lo, hi};
  }();
  return w == Wavelet::Haar ? haar : db2;
}

torch::Tensor circular_pad2d(const torch::Tensor& x, int64_t top, int64_t bottom, int64_t left, int64_t right) {
  const int64_t hd = x.dim() - 2, wd = x.dim() - 1;
  auto index = [&](int64_t n, int64_t before, int64_t after) {
    return torch::remainder(
        torch::arange(-before, n + after, torch::TensorOptions().dtype(torch::kLong).device(x.device())), n);
  };
  torch::Tensor y = x;
  if (top || bottom) y = y.index_select(hd, index(x.size(hd), top, bottom));
  if (left || right) y = y.index_select(wd, index(x.size(wd), left, right));
  return y;
}

namespace {

// [4, 1, K, K]: LL, LH, HL, HH as outer products (height filter x width filter).
torch::Tensor filter_bank(Wavelet w, const torch::TensorOptions& opts) {
  const auto& f = wavelet_filters(w);
  auto lo = torch::tensor(f.lo, torch::kDouble), hi = torch::tensor(f.hi, torch::kDouble);
  auto bank = torch::stack({torch::outer(lo, lo), torch::outer(hi, lo), torch::outer(lo, hi), torch::outer(hi, hi)});
  return bank.unsqueeze(1).to(opts);
}

int64_t taps(Wavelet w) { return static_cast<int64_t>(wavelet_filters(w).lo.size()); }

}  // namespace

SwtCoeffs swt2(const torch::Tensor& x, Wavelet w, int levels) {
  TORCH_CHECK(x.dim() == 4, "swt2 expects [B, C, H, W], got ", x.sizes());
  TORCH_CHECK(levels >= 1, "swt2 needs levels >= 1, got ", levels);
  const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3), K = taps(w);
  const auto bank = filter_bank(w, x.options());
  SwtCoeffs out;
  torch::Tensor a = x.reshape({B * C, 1, H, W});
  for (int j = 0; j < levels; ++j) {
    const int64_t d = int64_t{1} << j, pad = (K - 1) * d;
    auto c = torch::nn::functional::conv2d(circular_pad2d(a, 0, pad, 0, pad), bank,
                                           torch::nn::functional::Conv2dFuncOptions().dilation(d));  // [BC, 4, H, W]
    auto band = [&](int64_t i) { return c.select(1, i).reshape({B, C, H, W}); };
    out.details.push_back(SwtDetails{band(1), band(2), band(3)});
    a = c.narrow(1, 0, 1);
  }
  out.approx = a.reshape({B, C, H, W});
  return out;
}

torch::Tensor iswt2(const SwtCoeffs& c, Wavelet w) {
  TORCH_CHECK(c.approx.defined() && !c.details.empty(), "iswt2 needs an approximation and at least one level");
  const int64_t B = c.approx.size(0), C = c.approx.size(1), H = c.approx.size(2), W = c.approx.size(3), K = taps(w);
  // The adjoint of the correlation bank: the flipped filters, the 4 bands as input channels, the
  // periodic extension on the other side.
  const auto adjoint = filter_bank(w, c.approx.options()).flip({2, 3}).transpose(0, 1).contiguous();  // [1, 4, K, K]
  torch::Tensor a = c.approx.reshape({B * C, 1, H, W});
  for (int j = static_cast<int>(c.details.size()) - 1; j >= 0; --j) {
    const auto& d = c.details[static_cast<size_t>(j)];
    const int64_t dil = int64_t{1} << j, pad = (K - 1) * dil;
    auto bands = torch::cat(
        {a, d.lh.reshape({B * C, 1, H, W}), d.hl.reshape({B * C, 1, H, W}), d.hh.reshape({B * C, 1, H, W})}, 1);
    a = torch::nn::functional::conv2d(circular_pad2d(bands, pad, 0, pad, 0), adjoint,
                                      torch::nn::functional::Conv2dFuncOptions().dilation(dil)) *
        0.25;
  }
  return a.reshape({B, C, H, W});
}

namespace {

class SwtLoss final : public Loss {
 public:
  explicit SwtLoss(const SwtLossOptions& o) : o_(o) {
    std::vector<double> w = o.level_weights;
    if (w.empty()) w.assign(static_cast<size_t>(o.levels), 1.0);
    auto t = torch::tensor(w, torch::kDouble).to(torch::kFloat);
    if (o.learnable) {
      raw_ = register_parameter("raw_level_weights", torch::log(torch::expm1(t)));  // softplus^-1
    } else {
      fixed_ = register_buffer("level_weights", t);
    }
  }

  torch::Tensor level_weights() const {
    if (!o_.learnable) return fixed_;
    auto w = torch::softplus(raw_);
    return o_.mean_one ? w / w.mean() : w;
  }

  torch::Tensor forward(const LossInputs& in, LogValues& log) override {
    check_image_pair(in, "swt");
    const auto c = swt2(in.pred_image - in.target_image, o_.wavelet, o_.levels);
    const auto w = level_weights().to(in.pred_image.device(), in.pred_image.scalar_type());
    torch::Tensor total = torch::zeros({}, in.pred_image.options());
    for (int j = 0; j < o_.levels; ++j) {
      const auto& d = c.details[static_cast<size_t>(j)];
      auto lj = (d.lh.abs().mean() + d.hl.abs().mean() + d.hh.abs().mean()) / 3.0;
      total = total + w[j] * lj;
      log.emplace_back(fmt::format("swt/level{}", j + 1), lj.item<double>());
      if (o_.learnable) log.emplace_back(fmt::format("swt/w{}", j + 1), w[j].item<double>());
    }
    return total;
  }

 private:
  SwtLossOptions o_;
  torch::Tensor raw_, fixed_;
};

const Registration<LossFamily, SwtLossOptions> kSwt(kSwtSchema, [](const SwtLossOptions& o, BuildContext& ctx) {
  auto l = std::make_shared<SwtLoss>(o);
  l->weight = o.weight;
  l->to(torch::Device(ctx.device));
  return l;
});

}  // namespace
}  // namespace dul
