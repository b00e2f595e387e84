// torchscript: a model the user exported (Depth-Anything-v2 for depth, SAM for masks, ...) run by
// LibTorch. Input: RGB in [0, 1], normalised by mean/std, resized to input_size (or the image
// rounded to a multiple of size_multiple). Output: depth [1, H, W] or [1, 1, H, W] (min-max or
// scale-and-shift-invariant normalisation), or semantic logits [1, C, H, W] (argmax) or
// instance masks [N, H, W] / [1, N, H, W] (logits > 0, painted largest first into an id map).
#include <mutex>
#include "core/registry/build_context.h"
#include "priors/torchscript_prior_options.h"

#include <torch/script.h>
#include <torch/torch.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/runtime/runtime.h"
#include "priors/depth_normalize.h"
#include "priors/prior_source.h"

namespace dul {
namespace {

class TorchScriptPrior final : public PriorSource {
 public:
  TorchScriptPrior(TorchScriptOptions o, int kind) : o_(std::move(o)), kind_(kind), device_(resolve_device(o_.device)) {
    try {
      module_ = torch::jit::load(o_.model, device_);
    } catch (const c10::Error& e) {
      throw FormatError(o_.model + ": cannot load TorchScript model: " + e.what_without_backtrace());
    }
    module_.eval();
  }

  std::optional<PriorMap> compute(const PriorInput& in) override {
    int h = o_.input_size[0], w = o_.input_size[1];
    auto round_to = [&](int x) {
      return std::max(o_.size_multiple, (x + o_.size_multiple / 2) / o_.size_multiple * o_.size_multiple);
    };
    if (h <= 0 || w <= 0) {
      h = round_to(in.bgr.rows);
      w = round_to(in.bgr.cols);
    }
    cv::Mat rgb;
    cv::cvtColor(in.bgr, rgb, cv::COLOR_BGR2RGB);
    if (rgb.rows != h || rgb.cols != w) cv::resize(rgb, rgb, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
    torch::Tensor x =
        torch::from_blob(rgb.data, {1, h, w, 3}, torch::kUInt8).permute({0, 3, 1, 2}).to(torch::kFloat) / 255.0;
    x = (x - torch::tensor({o_.mean[0], o_.mean[1], o_.mean[2]}).view({1, 3, 1, 1}).to(torch::kFloat)) /
        torch::tensor({o_.std[0], o_.std[1], o_.std[2]}).view({1, 3, 1, 1}).to(torch::kFloat);
    torch::Tensor y;
    {
      std::lock_guard<std::mutex> lock(mu_);  // one forward at a time; it uses the intra-op threads
      torch::NoGradGuard ng;
      try {
        y = module_.forward({x.to(device_)}).toTensor().to(torch::kCPU, torch::kFloat);
      } catch (const c10::Error& e) {
        throw FormatError(o_.model + ": forward failed on " + in.image + ": " + e.what_without_backtrace());
      }
    }
    PriorMap m;
    m.meta["source"] = "torchscript " + o_.model;
    if (kind_ == kPriorDepth) {
      while (y.dim() > 2) y = y.squeeze(0);
      if (y.dim() != 2) throw FormatError(o_.model + ": a depth model must return [H, W], [1, H, W] or [1, 1, H, W]");
      torch::Tensor up = torch::nn::functional::interpolate(y.view({1, 1, y.size(0), y.size(1)}),
                                                            torch::nn::functional::InterpolateFuncOptions()
                                                                .size(std::vector<int64_t>{in.bgr.rows, in.bgr.cols})
                                                                .mode(torch::kBilinear)
                                                                .align_corners(false))
                             .view({in.bgr.rows, in.bgr.cols})
                             .contiguous();
      cv::Mat values(in.bgr.rows, in.bgr.cols, CV_32F, up.data_ptr<float>());
      m.map = normalize_depth(values.clone(), o_.normalization, o_.space, m.meta);
      return m;
    }
    // Semantic: class logits -> argmax, or instance mask logits -> id map.
    if (y.dim() == 4) y = y.squeeze(0);
    if (y.dim() != 3) throw FormatError(o_.model + ": a mask model must return [C, H, W] or [1, C, H, W]");
    torch::Tensor up =
        torch::nn::functional::interpolate(y.unsqueeze(0), torch::nn::functional::InterpolateFuncOptions()
                                                               .size(std::vector<int64_t>{in.bgr.rows, in.bgr.cols})
                                                               .mode(torch::kBilinear)
                                                               .align_corners(false))
            .squeeze(0);
    torch::Tensor ids;
    if (o_.semantic_output == SemanticOutput::Argmax) {
      ids = up.argmax(0) + 1;
    } else {
      torch::Tensor masks = up > 0;
      torch::Tensor area = masks.flatten(1).sum(1);
      torch::Tensor order = std::get<1>(area.sort(0, /*descending=*/true));
      ids = torch::zeros({in.bgr.rows, in.bgr.cols}, torch::kLong);
      for (int64_t k = 0; k < order.size(0); ++k) {  // largest first: small masks stay on top
        const int64_t idx = order[k].item<int64_t>();
        ids.masked_fill_(masks[idx], k + 1);
      }
    }
    ids = ids.clamp(0, 65535).to(torch::kInt32).contiguous();
    cv::Mat id32(in.bgr.rows, in.bgr.cols, CV_32S, ids.data_ptr<int32_t>());
    const double maxv = ids.max().item<int>();
    id32.convertTo(m.map, maxv > 255 ? CV_16U : CV_8U);
    m.meta["regions"] = static_cast<int>(maxv);
    return m;
  }

 private:
  TorchScriptOptions o_;
  int kind_;
  c10::Device device_;
  torch::jit::Module module_;
  std::mutex mu_;
};

const Registration<PriorFamily, TorchScriptOptions> kTorchScript(kTorchScriptSchema, [](const TorchScriptOptions& o,
                                                                                        BuildContext& ctx) {
  return std::make_shared<TorchScriptPrior>(o, prior_kind(ctx, "torchscript", {kPriorSemantic, kPriorDepth}));
});

}  // namespace
}  // namespace dul
