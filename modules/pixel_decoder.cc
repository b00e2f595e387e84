#include "modules/pixel_decoder.h"
#include "core/registry/build_context.h"
#include "modules/pixel_decoder_options.h"

#include <torch/nn/functional.h>
#include <torch/torch.h>

#include "core/error.h"
#include "modules/provisions.h"
#include "modules/weights.h"

namespace dul {

namespace F = torch::nn::functional;

namespace {
torch::Tensor up2(const torch::Tensor& x) {
  return F::interpolate(x,
                        F::InterpolateFuncOptions().scale_factor(std::vector<double>{2.0, 2.0}).mode(torch::kNearest));
}
int64_t groups_for(int64_t c, int64_t g) {
  while (g > 1 && c % g != 0) --g;
  return g;
}
}  // namespace

ResBlockImpl::ResBlockImpl(int64_t in, int64_t out, int64_t groups) {
  norm1 = register_module("norm1", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups_for(in, groups), in)));
  conv1 = register_module("conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3).padding(1)));
  norm2 = register_module("norm2", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups_for(out, groups), out)));
  conv2 = register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(out, out, 3).padding(1)));
  if (in != out) shortcut = register_module("shortcut", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1)));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor h = conv2(F::silu(norm2(conv1(F::silu(norm1(x))))));
  return (shortcut ? shortcut(x) : x) + h;
}

ConvNextBlockImpl::ConvNextBlockImpl(int64_t c) {
  dwconv = register_module("dwconv", torch::nn::Conv2d(torch::nn::Conv2dOptions(c, c, 7).padding(3).groups(c)));
  norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({c}).eps(1e-6)));
  pwconv1 = register_module("pwconv1", torch::nn::Linear(c, 4 * c));
  pwconv2 = register_module("pwconv2", torch::nn::Linear(4 * c, c));
  gamma = register_parameter("gamma", torch::full({c}, 1e-6));  // layer scale, as ConvNeXt initialises it
}

torch::Tensor ConvNextBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor h = dwconv(x).permute({0, 2, 3, 1});
  h = pwconv2(F::gelu(pwconv1(norm(h)))) * gamma;
  return x + h.permute({0, 3, 1, 2});
}

CbamImpl::CbamImpl(int64_t c, int64_t reduction) {
  const int64_t hidden = std::max<int64_t>(1, c / reduction);
  fc1 = register_module("fc1", torch::nn::Linear(c, hidden));
  fc2 = register_module("fc2", torch::nn::Linear(hidden, c));
  spatial = register_module("spatial", torch::nn::Conv2d(torch::nn::Conv2dOptions(2, 1, 7).padding(3)));
}

torch::Tensor CbamImpl::forward(const torch::Tensor& x) {
  auto mlp = [&](const torch::Tensor& v) { return fc2(F::relu(fc1(v))); };
  const torch::Tensor ca = torch::sigmoid(mlp(x.mean({2, 3})) + mlp(std::get<0>(x.flatten(2).max(2))));
  torch::Tensor h = x * ca.unsqueeze(-1).unsqueeze(-1);
  const torch::Tensor s = torch::cat({h.mean(1, true), std::get<0>(h.max(1, true))}, 1);
  return h * torch::sigmoid(spatial(s));
}

PixelDecoderImpl::PixelDecoderImpl(PixelDecoderConfig c) : c_(std::move(c)) {
  if (c_.feature_channels.size() != c_.feature_levels.size() || c_.feature_channels.empty())
    throw Error("pixel_decoder: needs the ControlNet's feature channels and levels");
  const int64_t levels = c_.feature_levels.back() + 1;
  skip_index_.assign(static_cast<size_t>(levels), -1);
  for (size_t i = 0; i < c_.feature_levels.size(); ++i)
    skip_index_[static_cast<size_t>(c_.feature_levels[i])] = static_cast<int64_t>(i);
  const int64_t w = c_.width;
  in_proj = register_module("in_proj", torch::nn::Conv2d(torch::nn::Conv2dOptions(c_.mid_channels, w, 1)));
  for (int64_t l = levels - 1; l >= 0; --l) {
    const int64_t skip = c_.feature_channels[static_cast<size_t>(skip_index_[static_cast<size_t>(l)])];
    res_.push_back(ResBlock(w + skip, w, c_.groups));
    next_.push_back(ConvNextBlock(w));
    cbam_.push_back(Cbam(w));
    torch::nn::ModuleList stage;
    stage->push_back(res_.back());
    stage->push_back(next_.back());
    stage->push_back(cbam_.back());
    stages->push_back(stage);
  }
  register_module("stages", stages);
  int64_t prev = w;
  for (int64_t s = 0; s < c_.image_upsamples; ++s) {
    const int64_t next = std::max<int64_t>(16, prev / 2);
    image_res_.push_back(ResBlock(prev, next, c_.groups));
    image_stages->push_back(image_res_.back());
    prev = next;
  }
  register_module("image_stages", image_stages);
  out_norm =
      register_module("out_norm", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups_for(prev, c_.groups), prev)));
  out = register_module("out", torch::nn::Conv2d(torch::nn::Conv2dOptions(prev, 3, 3).padding(1)));
}

torch::Tensor PixelDecoderImpl::forward(const torch::Tensor& mid, const std::vector<torch::Tensor>& features) {
  torch::Tensor h = in_proj(mid);
  const int64_t levels = static_cast<int64_t>(skip_index_.size());
  for (int64_t k = 0; k < levels; ++k) {
    const int64_t level = levels - 1 - k;
    if (k > 0) h = up2(h);
    const torch::Tensor& skip = features.at(static_cast<size_t>(skip_index_[static_cast<size_t>(level)]));
    h = cbam_[static_cast<size_t>(k)](
        next_[static_cast<size_t>(k)](res_[static_cast<size_t>(k)](torch::cat({h, skip}, 1))));
  }
  for (auto& r : image_res_) h = r(up2(h));
  return torch::tanh(out(F::silu(out_norm(h))));
}

namespace {

const Registration<ModuleFamily, PixelDecoderOptions> kPixelDecoder(
    kPixelDecoderSchema,
    [](const PixelDecoderOptions& o, BuildContext& ctx) {
      PixelDecoderConfig c;
      const ControlNetShape& cn = ctx.need<ControlNetShape>();
      c.feature_channels = cn.feature_channels;
      c.feature_levels = cn.feature_levels;
      c.mid_channels = cn.mid_channels;
      c.width = o.width > 0 ? o.width : (o.preset == Preset::Sd15 ? 128 : 32);
      int64_t ups = 0;
      while ((int64_t(1) << ups) < ctx.need<VaeShape>().downscale) ++ups;
      c.image_upsamples = ups;
      auto m = std::make_shared<PixelDecoderImpl>(c);
      if (!o.weights.empty()) load_weights(*m, o.weights);
      set_trainable(*m, o.trainable);
      return m;
    },
    Wiring::needing<ControlNetShape, VaeShape>());

}  // namespace
}  // namespace dul
