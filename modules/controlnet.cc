#include "modules/controlnet.h"
#include "core/registry/build_context.h"
#include "modules/controlnet_options.h"

#include <torch/nn/functional.h>
#include <torch/nn/init.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/runtime/log.h"
#include "modules/provisions.h"
#include "modules/weights.h"

namespace dul {

namespace F = torch::nn::functional;

namespace {

torch::nn::Conv2d zero_conv(int64_t in, int64_t out, int64_t k = 1, int64_t pad = 0) {
  torch::nn::Conv2d c(torch::nn::Conv2dOptions(in, out, k).padding(pad));
  torch::NoGradGuard ng;
  c->weight.zero_();
  c->bias.zero_();
  return c;
}

class TimeEmbeddingImpl : public torch::nn::Module {
 public:
  TimeEmbeddingImpl(int64_t in, int64_t dim) {
    linear_1 = register_module("linear_1", LoraLinear(in, dim));
    linear_2 = register_module("linear_2", LoraLinear(dim, dim));
  }
  torch::Tensor forward(const torch::Tensor& x) { return linear_2(F::silu(linear_1(x))); }

 private:
  LoraLinear linear_1{nullptr}, linear_2{nullptr};
};
TORCH_MODULE(TimeEmbedding);

// ControlNetConditioningEmbedding: SiLU between convs; odd-indexed blocks have stride 2.
class CondEmbeddingImpl : public torch::nn::Module {
 public:
  CondEmbeddingImpl(int64_t in, const std::vector<int64_t>& ch, int64_t out) {
    conv_in = register_module("conv_in", LoraConv2d(in, ch[0], 3, 1, 1));
    for (size_t i = 0; i + 1 < ch.size(); ++i) {
      convs.push_back(LoraConv2d(ch[i], ch[i], 3, 1, 1));
      blocks->push_back(convs.back());
      convs.push_back(LoraConv2d(ch[i], ch[i + 1], 3, 2, 1));
      blocks->push_back(convs.back());
    }
    register_module("blocks", blocks);
    conv_out = register_module("conv_out", zero_conv(ch.back(), out, 3, 1));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    torch::Tensor h = F::silu(conv_in(x));
    for (auto& c : convs) h = F::silu(c(h));
    return conv_out(h);
  }

 private:
  LoraConv2d conv_in{nullptr};
  torch::nn::ModuleList blocks;
  std::vector<LoraConv2d> convs;
  torch::nn::Conv2d conv_out{nullptr};
};
TORCH_MODULE(CondEmbedding);

// UNetMidBlock2DCrossAttn: resnet, transformer, resnet (attentions registered first).
class MidBlockImpl : public torch::nn::Module {
 public:
  MidBlockImpl(int64_t c, int64_t temb, int64_t heads, int64_t cross, int64_t groups, bool query_positions) {
    attn = Transformer2D(c, heads, cross, groups, query_positions);
    attentions->push_back(attn);
    register_module("attentions", attentions);
    r0 = ResnetBlock(c, c, temb, groups, 1e-5);
    r1 = ResnetBlock(c, c, temb, groups, 1e-5);
    resnets->push_back(r0);
    resnets->push_back(r1);
    register_module("resnets", resnets);
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb, const torch::Tensor& ctx) {
    return r1(attn(r0(x, temb), ctx), temb);
  }

 private:
  torch::nn::ModuleList attentions, resnets;
  Transformer2D attn{nullptr};
  ResnetBlock r0{nullptr}, r1{nullptr};
};
TORCH_MODULE(MidBlock);

}  // namespace

// CrossAttnDownBlock2D (with attentions) or DownBlock2D (without).
class ControlNetImpl::DownBlockImpl : public torch::nn::Module {
 public:
  DownBlockImpl(int64_t in, int64_t out, int64_t temb, int64_t layers, bool cross, bool down,
                const ControlNetConfig& c) {
    if (cross) {
      for (int64_t l = 0; l < layers; ++l) {
        attns.push_back(Transformer2D(out, c.heads, c.cross_attention_dim, c.groups, c.query_positions));
        attentions->push_back(attns.back());
      }
      register_module("attentions", attentions);
    }
    for (int64_t l = 0; l < layers; ++l) {
      res.push_back(ResnetBlock(l == 0 ? in : out, out, temb, c.groups, 1e-5));
      resnets->push_back(res.back());
    }
    register_module("resnets", resnets);
    if (down) {
      ds = Downsample(out, 1);
      downsamplers->push_back(ds);
      register_module("downsamplers", downsamplers);
    }
  }
  // Appends each resnet/attention output and the downsampler's to `states`.
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& temb, const torch::Tensor& ctx,
                        std::vector<torch::Tensor>& states) {
    for (size_t l = 0; l < res.size(); ++l) {
      x = res[l](x, temb);
      if (!attns.empty()) x = attns[l](x, ctx);
      states.push_back(x);
    }
    if (ds) {
      x = ds(x);
      states.push_back(x);
    }
    return x;
  }
  bool has_down() const { return !ds.is_empty(); }

 private:
  torch::nn::ModuleList attentions, resnets, downsamplers;
  std::vector<Transformer2D> attns;
  std::vector<ResnetBlock> res;
  Downsample ds{nullptr};
};

ControlNetImpl::ControlNetImpl(ControlNetConfig c) : c_(std::move(c)) {
  if (c_.block_out.size() != c_.cross_attention.size())
    throw Error("controlnet: block_out and cross_attention need one entry per block");
  const int64_t temb = c_.time_embed_dim();
  conv_in = register_module("conv_in", LoraConv2d(c_.in_channels, c_.block_out[0], 3, 1, 1));
  time_embedding_ = register_module("time_embedding", TimeEmbedding(c_.block_out[0], temb).ptr());
  cond_embedding_ = register_module("controlnet_cond_embedding",
                                    CondEmbedding(c_.conditioning_channels, c_.cond_embedding, c_.block_out[0]).ptr());
  int64_t prev = c_.block_out[0];
  for (size_t i = 0; i < c_.block_out.size(); ++i) {
    blocks_.push_back(std::make_shared<DownBlockImpl>(prev, c_.block_out[i], temb, c_.layers_per_block,
                                                      c_.cross_attention[i], i + 1 < c_.block_out.size(), c_));
    down_blocks->push_back(blocks_.back());
    prev = c_.block_out[i];
  }
  register_module("down_blocks", down_blocks);
  for (int64_t ch : feature_channels()) {
    zero_convs_.push_back(zero_conv(ch, ch));
    controlnet_down_blocks->push_back(zero_convs_.back());
  }
  register_module("controlnet_down_blocks", controlnet_down_blocks);
  controlnet_mid_block = register_module("controlnet_mid_block", zero_conv(prev, prev));
  mid_block_ = register_module(
      "mid_block", MidBlock(prev, temb, c_.heads, c_.cross_attention_dim, c_.groups, c_.query_positions).ptr());
}

std::vector<int64_t> ControlNetImpl::feature_channels() const {
  std::vector<int64_t> ch{c_.block_out[0]};
  for (size_t i = 0; i < c_.block_out.size(); ++i) {
    for (int64_t l = 0; l < c_.layers_per_block; ++l) ch.push_back(c_.block_out[i]);
    if (i + 1 < c_.block_out.size()) ch.push_back(c_.block_out[i]);
  }
  return ch;
}

ControlNetOutput ControlNetImpl::forward(const torch::Tensor& z_t, const torch::Tensor& t, const torch::Tensor& tokens,
                                         const torch::Tensor& cond, ControlNetPass pass) {
  auto& te = static_cast<TimeEmbeddingImpl&>(*time_embedding_);
  auto& ce = static_cast<CondEmbeddingImpl&>(*cond_embedding_);
  auto& mid = static_cast<MidBlockImpl&>(*mid_block_);
  torch::Tensor steps = t.dim() == 0 ? t.expand({z_t.size(0)}) : t;
  const torch::Tensor temb = te.forward(timestep_embedding(steps, c_.block_out[0]).to(z_t.dtype()));
  torch::Tensor h = conv_in(z_t) + ce.forward(cond);
  ControlNetOutput out;
  out.down_features.push_back(h);
  for (auto& b : blocks_) h = b->forward(h, temb, tokens, out.down_features);
  h = mid.forward(h, temb, tokens);
  out.mid_feature = h;
  if (pass == ControlNetPass::MidOnly) {
    out.down_features.clear();
    if (c_.features == ControlNetFeatures::Residuals) out.mid_feature = out.mid_residual = controlnet_mid_block(h);
    return out;
  }
  for (size_t i = 0; i < out.down_features.size(); ++i)
    out.down_residuals.push_back(zero_convs_[i](out.down_features[i]));
  out.mid_residual = controlnet_mid_block(h);
  if (c_.features == ControlNetFeatures::Residuals) {
    out.down_features = out.down_residuals;
    out.mid_feature = out.mid_residual;
  }
  return out;
}

namespace {

const Registration<ModuleFamily, ControlNetOptions> kControlNet(
    kControlNetSchema,
    [](const ControlNetOptions& o, BuildContext& ctx) {
      ControlNetConfig c = ControlNetConfig::preset(o.preset);
      if (o.cross_attention_dim > 0) c.cross_attention_dim = o.cross_attention_dim;
      c.query_positions = o.query_positions;
      c.features = o.features;
      if (!o.block_out.empty()) {
        c.block_out = o.block_out;
        c.cross_attention.assign(o.block_out.size(), true);
        c.cross_attention.back() = false;
      }
      auto m = std::make_shared<ControlNetImpl>(c);
      if (!o.init_from_unet.empty()) {
        // from_unet: the UNet's conv_in, time_embedding, down_blocks and mid_block; the
        // conditioning embedding and the zero convs keep their fresh initialisation.
        LoadOptions lo;
        lo.strict = false;
        const LoadReport r = load_weights(*m, o.init_from_unet, lo);
        for (const auto& k : r.missing)
          if (k.rfind("controlnet_", 0) != 0)
            throw FormatError(o.init_from_unet + ": the UNet checkpoint lacks '" + k + "' (" + r.summary() + ")");
        if (!r.mismatched.empty()) throw FormatError(o.init_from_unet + ": " + r.summary());
        spdlog::info("controlnet: initialised {} tensors from the UNet {}", r.loaded, o.init_from_unet);
      }
      if (!o.weights.empty()) load_weights(*m, o.weights);
      set_trainable(*m, o.trainable);
      const bool train_cond = o.cond_embedding == CondEmbeddingTraining::Train ||
                              (o.cond_embedding == CondEmbeddingTraining::Auto && o.weights.empty());
      if (train_cond) set_trainable(m->cond_embedding(), true);
      ControlNetShape shape;
      shape.cross_attention_dim = c.cross_attention_dim;
      shape.mid_channels = c.block_out.back();
      shape.downscale = int64_t(1) << (c.block_out.size() - 1);
      // The pixel decoder's skips: each down feature's channels and resolution level.
      shape.feature_levels = {0};
      for (size_t i = 0; i < c.block_out.size(); ++i) {
        for (int64_t l = 0; l < c.layers_per_block; ++l) shape.feature_levels.push_back(static_cast<int64_t>(i));
        if (i + 1 < c.block_out.size()) shape.feature_levels.push_back(static_cast<int64_t>(i + 1));
      }
      shape.feature_channels = m->feature_channels();
      ctx.provide(std::move(shape));
      ctx.provide(ControlNetModule{std::static_pointer_cast<torch::nn::Module>(m)});
      return m;
    },
    Wiring::providing_only<ControlNetShape, ControlNetModule>());

}  // namespace
}  // namespace dul
