#include "modules/heads.h"
#include "core/registry/build_context.h"
#include "modules/heads_options.h"

#include <fmt/format.h>
#include <torch/nn/functional.h>
#include <torch/torch.h>

#include "core/error.h"
#include "modules/provisions.h"
#include "modules/weights.h"

namespace dul {

namespace F = torch::nn::functional;

ProjectorImpl::ProjectorImpl(ProjectorKind kind, int64_t feature_dim, int64_t tokens, int64_t dim, int64_t hidden,
                             int64_t layers, int64_t heads, bool positional)
    : kind_(kind), tokens_(tokens), dim_(dim), positional_(positional) {
  if (kind == ProjectorKind::Mlp) {
    fc1 = register_module("fc1", torch::nn::Linear(feature_dim, hidden));
    fc2 = register_module("fc2", torch::nn::Linear(hidden, tokens * dim));
  } else if (kind == ProjectorKind::Spatial) {
    kv_proj = register_module("kv_proj", torch::nn::Linear(feature_dim, dim));
  } else {
    if (dim % heads != 0)
      throw Error("projector: dim " + std::to_string(dim) + " is not divisible by heads " + std::to_string(heads));
    queries = register_parameter("queries", torch::randn({tokens, dim}) * 0.02);
    kv_proj = register_module("kv_proj", torch::nn::Linear(feature_dim, dim));
    for (int64_t l = 0; l < layers; ++l) {
      norms_.push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
      layer_norms->push_back(norms_.back());
      cross_.push_back(Attention(AttentionOptions{dim, dim, heads, dim / heads, false, 0, 1e-6, false}));
      cross_attn->push_back(cross_.back());
      ff_.push_back(FeedForward(dim, 2));
      feed_forward->push_back(ff_.back());
    }
    register_module("layer_norms", layer_norms);
    register_module("cross_attn", cross_attn);
    register_module("feed_forward", feed_forward);
  }
  norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
}

torch::Tensor ProjectorImpl::forward(const PromptFeatures& f) {
  const int64_t B = f.global.size(0);
  if (kind_ == ProjectorKind::Mlp) return norm(fc2(F::gelu(fc1(f.global))).view({B, tokens_, dim_}));
  if (kind_ == ProjectorKind::Spatial) {
    // One token per cell of the feature map, then the global one. The position codes go on after
    // the norm, so that they stay as sharp as those of the ControlNet's queries
    // (controlnet.query_positions), which then find their own cell by the codes' dot product.
    torch::Tensor cells = norm(kv_proj(f.spatial.flatten(2).transpose(1, 2)));
    if (positional_)
      cells = cells + position_codes(f.spatial.size(2), f.spatial.size(3), dim_, cells.options()).unsqueeze(0);
    return torch::cat({cells, norm(kv_proj(f.global)).unsqueeze(1)}, 1);
  }
  // query: the feature map as keys and values, [B, h*w, C] plus the global token.
  torch::Tensor kv = f.spatial.flatten(2).transpose(1, 2);
  if (positional_)
    kv = kv + position_codes(f.spatial.size(2), f.spatial.size(3), kv.size(2), kv.options()).unsqueeze(0);
  kv = kv_proj(torch::cat({kv, f.global.unsqueeze(1)}, 1));
  torch::Tensor q = queries.unsqueeze(0).expand({B, tokens_, dim_});
  for (size_t l = 0; l < cross_.size(); ++l) {
    q = q + cross_[l](norms_[l](q), kv);
    q = q + ff_[l](q);
  }
  return norm(q);
}

CondEncoderImpl::CondEncoderImpl(int64_t width, int64_t layers, bool presence_planes)
    : presence_planes_(presence_planes) {
  int64_t prev = presence_planes ? 6 : 3;  // three priors (and their three mask planes)
  for (int64_t l = 0; l < layers; ++l) {
    layers_.push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(prev, width, 3).padding(1)));
    convs->push_back(layers_.back());
    prev = width;
  }
  register_module("convs", convs);
  out = register_module("out", torch::nn::Conv2d(torch::nn::Conv2dOptions(prev, 3, 3).padding(1)));
}

torch::Tensor CondEncoderImpl::forward(const torch::Tensor& priors, const torch::Tensor& mask) {
  const torch::Tensor planes = mask.to(priors.dtype()).view({mask.size(0), mask.size(1), 1, 1}).expand_as(priors);
  torch::Tensor h = presence_planes_ ? torch::cat({priors * planes, planes}, 1) : priors * planes;
  for (auto& c : layers_) h = F::silu(c(h));
  return torch::sigmoid(out(h));
}

LatentHeadImpl::LatentHeadImpl(int64_t in, int64_t width, int64_t upsamples, int64_t latent_channels, int64_t groups) {
  in_proj = register_module("in_proj", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, width, 1)));
  for (int64_t s = 0; s < upsamples; ++s) {
    convs_.push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(width, width, 3).padding(1)));
    stages->push_back(convs_.back());
    norms_.push_back(torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, width)));
    norms->push_back(norms_.back());
  }
  register_module("stages", stages);
  register_module("norms", norms);
  out = register_module("out", torch::nn::Conv2d(torch::nn::Conv2dOptions(width, latent_channels, 3).padding(1)));
}

torch::Tensor LatentHeadImpl::forward(const torch::Tensor& mid) {
  torch::Tensor h = in_proj(mid);
  for (size_t s = 0; s < convs_.size(); ++s) {
    h = F::interpolate(h,
                       F::InterpolateFuncOptions().scale_factor(std::vector<double>{2.0, 2.0}).mode(torch::kNearest));
    h = F::silu(norms_[s](convs_[s](h)));
  }
  return out(h);
}

namespace {

template <class M>
std::shared_ptr<M> finish(std::shared_ptr<M> m, const ComponentCommon& o) {
  if (!o.weights.empty()) load_weights(*m, o.weights);
  set_trainable(*m, o.trainable);
  return m;
}

const Registration<ModuleFamily, ProjectorOptions> kProjector(
    kProjectorSchema,
    [](const ProjectorOptions& o, BuildContext& ctx) {
      const int64_t dim = o.dim > 0 ? o.dim : ctx.need<ControlNetShape>().cross_attention_dim;
      const int64_t feat = ctx.need<PromptFeatureWidth>().dim;
      if (dim % o.heads != 0)
        throw ConfigError(
            fmt::format("projector.heads: {} heads do not divide the token width {} (projector.dim, or the "
                        "ControlNet's cross_attention_dim when it is 0)",
                        o.heads, dim));
      return finish(
          std::make_shared<ProjectorImpl>(o.kind, feat, o.tokens, dim, o.hidden, o.layers, o.heads, o.positional), o);
    },
    Wiring::needing<ControlNetShape, PromptFeatureWidth>());

const Registration<ModuleFamily, CondEncoderOptions> kCondEncoder(kCondEncoderSchema, [](const CondEncoderOptions& o,
                                                                                         BuildContext&) {
  return finish(std::make_shared<CondEncoderImpl>(o.width, o.layers, o.presence_planes), o);
});

const Registration<ModuleFamily, LatentHeadOptions> kLatentHead(
    kLatentHeadSchema,
    [](const LatentHeadOptions& o, BuildContext& ctx) {
      const bool sd15 = o.preset == Preset::Sd15;
      const int64_t width = o.width > 0 ? o.width : (sd15 ? 256 : 32);
      const ControlNetShape& cn = ctx.need<ControlNetShape>();
      int64_t ups = 0;
      while ((int64_t(1) << ups) < cn.downscale) ++ups;
      return finish(std::make_shared<LatentHeadImpl>(cn.mid_channels, width, ups, ctx.need<VaeShape>().latent_channels,
                                                     width >= 32 ? 8 : 1),
                    o);
    },
    Wiring::needing<ControlNetShape, VaeShape>());

}  // namespace
}  // namespace dul
