#include "modules/vae.h"
#include "core/registry/build_context.h"
#include "modules/vae_options.h"

#include <torch/nn/functional.h>
#include <torch/torch.h>

#include "core/runtime/log.h"
#include "modules/provisions.h"
#include "modules/weights.h"

namespace dul {

namespace F = torch::nn::functional;

VaeConfig VaeConfig::preset(Preset p) {
  VaeConfig c;
  if (p == Preset::Tiny) {
    c.block_out = {16, 32, 32, 32};
    c.layers_per_block = 1;
    c.groups = 8;
  }
  return c;
}

namespace {

// UNetMidBlock2D of the VAE: resnet, single-head attention with group norm and residual, resnet.
class VaeMidBlockImpl : public torch::nn::Module {
 public:
  VaeMidBlockImpl(int64_t c, int64_t groups) {
    attn = Attention(AttentionOptions{c, 0, 1, c, true, groups, 1e-6, true});
    attentions->push_back(attn);
    register_module("attentions", attentions);
    r0 = ResnetBlock(c, c, 0, groups, 1e-6);
    r1 = ResnetBlock(c, c, 0, groups, 1e-6);
    resnets->push_back(r0);
    resnets->push_back(r1);
    register_module("resnets", resnets);
  }
  torch::Tensor forward(const torch::Tensor& x) { return r1(attn(r0(x))); }

 private:
  torch::nn::ModuleList attentions, resnets;
  Attention attn{nullptr};
  ResnetBlock r0{nullptr}, r1{nullptr};
};
TORCH_MODULE(VaeMidBlock);

class DownEncoderBlockImpl : public torch::nn::Module {
 public:
  DownEncoderBlockImpl(int64_t in, int64_t out, int64_t layers, int64_t groups, bool down) {
    for (int64_t l = 0; l < layers; ++l) {
      blocks.push_back(ResnetBlock(l == 0 ? in : out, out, 0, groups, 1e-6));
      resnets->push_back(blocks.back());
    }
    register_module("resnets", resnets);
    if (down) {
      ds = Downsample(out, 0);
      downsamplers->push_back(ds);
      register_module("downsamplers", downsamplers);
    }
  }
  torch::Tensor forward(torch::Tensor x) {
    for (auto& b : blocks) x = b(x);
    return ds ? ds(x) : x;
  }

 private:
  torch::nn::ModuleList resnets, downsamplers;
  std::vector<ResnetBlock> blocks;
  Downsample ds{nullptr};
};
TORCH_MODULE(DownEncoderBlock);

class UpDecoderBlockImpl : public torch::nn::Module {
 public:
  UpDecoderBlockImpl(int64_t in, int64_t out, int64_t layers, int64_t groups, bool up) {
    for (int64_t l = 0; l < layers; ++l) {
      blocks.push_back(ResnetBlock(l == 0 ? in : out, out, 0, groups, 1e-6));
      resnets->push_back(blocks.back());
    }
    register_module("resnets", resnets);
    if (up) {
      us = Upsample(out);
      upsamplers->push_back(us);
      register_module("upsamplers", upsamplers);
    }
  }
  torch::Tensor forward(torch::Tensor x) {
    for (auto& b : blocks) x = b(x);
    return us ? us(x) : x;
  }

 private:
  torch::nn::ModuleList resnets, upsamplers;
  std::vector<ResnetBlock> blocks;
  Upsample us{nullptr};
};
TORCH_MODULE(UpDecoderBlock);

}  // namespace

class VaeImpl::EncoderImpl : public torch::nn::Module {
 public:
  explicit EncoderImpl(const VaeConfig& c) {
    conv_in = register_module("conv_in", torch::nn::Conv2d(torch::nn::Conv2dOptions(3, c.block_out[0], 3).padding(1)));
    int64_t prev = c.block_out[0];
    for (size_t i = 0; i < c.block_out.size(); ++i) {
      blocks.push_back(
          DownEncoderBlock(prev, c.block_out[i], c.layers_per_block, c.groups, i + 1 < c.block_out.size()));
      down_blocks->push_back(blocks.back());
      prev = c.block_out[i];
    }
    register_module("down_blocks", down_blocks);
    mid_block = register_module("mid_block", VaeMidBlock(prev, c.groups));
    conv_norm_out =
        register_module("conv_norm_out", torch::nn::GroupNorm(torch::nn::GroupNormOptions(c.groups, prev).eps(1e-6)));
    conv_out = register_module("conv_out",
                               torch::nn::Conv2d(torch::nn::Conv2dOptions(prev, 2 * c.latent_channels, 3).padding(1)));
  }
  torch::Tensor forward(torch::Tensor x) {
    x = conv_in(x);
    for (auto& b : blocks) x = b(x);
    x = mid_block(x);
    return conv_out(F::silu(conv_norm_out(x)));
  }

 private:
  torch::nn::Conv2d conv_in{nullptr}, conv_out{nullptr};
  torch::nn::ModuleList down_blocks;
  std::vector<DownEncoderBlock> blocks;
  VaeMidBlock mid_block{nullptr};
  torch::nn::GroupNorm conv_norm_out{nullptr};
};

class VaeImpl::DecoderImpl : public torch::nn::Module {
 public:
  explicit DecoderImpl(const VaeConfig& c) {
    const int64_t top = c.block_out.back();
    conv_in =
        register_module("conv_in", torch::nn::Conv2d(torch::nn::Conv2dOptions(c.latent_channels, top, 3).padding(1)));
    // diffusers registers up_blocks before mid_block (the state_dict order follows).
    register_module("up_blocks", up_blocks);
    std::vector<int64_t> rev(c.block_out.rbegin(), c.block_out.rend());
    int64_t prev = top;
    for (size_t i = 0; i < rev.size(); ++i) {
      blocks.push_back(UpDecoderBlock(prev, rev[i], c.layers_per_block + 1, c.groups, i + 1 < rev.size()));
      up_blocks->push_back(blocks.back());
      prev = rev[i];
    }
    mid_block = register_module("mid_block", VaeMidBlock(top, c.groups));
    conv_norm_out =
        register_module("conv_norm_out", torch::nn::GroupNorm(torch::nn::GroupNormOptions(c.groups, prev).eps(1e-6)));
    conv_out = register_module("conv_out", torch::nn::Conv2d(torch::nn::Conv2dOptions(prev, 3, 3).padding(1)));
  }
  torch::Tensor forward(torch::Tensor z) {
    z = mid_block(conv_in(z));
    for (auto& b : blocks) z = b(z);
    return conv_out(F::silu(conv_norm_out(z)));
  }

 private:
  torch::nn::Conv2d conv_in{nullptr}, conv_out{nullptr};
  torch::nn::ModuleList up_blocks;
  std::vector<UpDecoderBlock> blocks;
  VaeMidBlock mid_block{nullptr};
  torch::nn::GroupNorm conv_norm_out{nullptr};
};

torch::Tensor Posterior::sample(torch::Generator gen) const {
  const torch::Tensor eps = gen.defined() ? at::randn(mean.sizes(), gen, mean.options()) : torch::randn_like(mean);
  return mean + torch::exp(0.5 * logvar) * eps;
}

VaeImpl::VaeImpl(VaeConfig c) : c_(std::move(c)) {
  encoder_ = register_module("encoder", std::make_shared<EncoderImpl>(c_));
  decoder_ = register_module("decoder", std::make_shared<DecoderImpl>(c_));
  const int64_t z2 = 2 * c_.latent_channels, z = c_.latent_channels;
  quant_conv = register_module("quant_conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(z2, z2, 1)));
  post_quant_conv = register_module("post_quant_conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(z, z, 1)));
}

Posterior VaeImpl::encode(const torch::Tensor& image) {
  auto* enc = static_cast<EncoderImpl*>(encoder_.get());
  torch::Tensor moments = quant_conv(enc->forward(image));
  auto parts = moments.chunk(2, 1);
  return Posterior{parts[0], parts[1].clamp(-30.0, 20.0)};
}

torch::Tensor VaeImpl::decode(const torch::Tensor& latent) {
  auto* dec = static_cast<DecoderImpl*>(decoder_.get());
  return dec->forward(post_quant_conv(latent));
}

namespace {

// Older diffusers files (before 0.14) name the mid attention query/key/value/proj_attn; the
// original LDM layout also stores them as 1x1 convs (squeezed on load by load_weights).
const std::vector<std::pair<std::string, std::string>> kLegacyVaeNames = {
    {".query.", ".to_q."}, {".key.", ".to_k."}, {".value.", ".to_v."}, {".proj_attn.", ".to_out.0."}};

const Registration<ModuleFamily, VaeOptions> kVae(
    kVaeSchema,
    [](const VaeOptions& o, BuildContext& ctx) {
      VaeConfig c = VaeConfig::preset(o.preset);
      if (!o.block_out.empty()) c.block_out = o.block_out;
      if (o.scaling_factor > 0) c.scaling_factor = o.scaling_factor;
      auto m = std::make_shared<VaeImpl>(c);
      if (!o.weights.empty()) load_weights(*m, o.weights, LoadOptions{true, {}, kLegacyVaeNames});
      set_trainable(*m, o.trainable);
      ctx.provide(VaeShape{c.latent_channels, c.downscale()});
      return m;
    },
    Wiring::providing_only<VaeShape>());

}  // namespace
}  // namespace dul
