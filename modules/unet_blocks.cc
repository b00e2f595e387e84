#include "modules/unet_blocks.h"

#include <cmath>

#include <torch/nn/functional.h>

#include "core/runtime/flops.h"
#include "core/runtime/torch_compat.h"

namespace dul {

namespace F = torch::nn::functional;

ResnetBlockImpl::ResnetBlockImpl(int64_t in, int64_t out, int64_t temb, int64_t groups, double eps) {
  norm1 = register_module("norm1", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, in).eps(eps)));
  conv1 = register_module("conv1", LoraConv2d(in, out, 3, 1, 1));
  if (temb > 0) time_emb_proj = register_module("time_emb_proj", LoraLinear(temb, out));
  norm2 = register_module("norm2", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, out).eps(eps)));
  conv2 = register_module("conv2", LoraConv2d(out, out, 3, 1, 1));
  if (in != out) conv_shortcut = register_module("conv_shortcut", LoraConv2d(in, out, 1, 1, 0));
}

torch::Tensor ResnetBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& temb) {
  torch::Tensor h = conv1(F::silu(norm1(x)));
  if (time_emb_proj && temb.defined()) h = h + time_emb_proj(F::silu(temb)).unsqueeze(-1).unsqueeze(-1);
  h = conv2(F::silu(norm2(h)));
  return (conv_shortcut ? conv_shortcut(x) : x) + h;
}

DownsampleImpl::DownsampleImpl(int64_t c, int64_t padding) : padding_(padding) {
  conv = register_module("conv", LoraConv2d(c, c, 3, 2, padding));
}

torch::Tensor DownsampleImpl::forward(const torch::Tensor& x) {
  if (padding_ == 0) return conv(F::pad(x, F::PadFuncOptions({0, 1, 0, 1})));
  return conv(x);
}

UpsampleImpl::UpsampleImpl(int64_t c) { conv = register_module("conv", LoraConv2d(c, c, 3, 1, 1)); }

torch::Tensor UpsampleImpl::forward(const torch::Tensor& x) {
  return conv(
      F::interpolate(x, F::InterpolateFuncOptions().scale_factor(std::vector<double>{2.0, 2.0}).mode(torch::kNearest)));
}

AttentionImpl::AttentionImpl(const AttentionOptions& o) : o_(o) {
  const int64_t inner = o.heads * o.dim_head, kv = o.cross_dim > 0 ? o.cross_dim : o.query_dim;
  if (o.norm_groups > 0)
    group_norm = register_module(
        "group_norm", torch::nn::GroupNorm(torch::nn::GroupNormOptions(o.norm_groups, o.query_dim).eps(o.eps)));
  to_q = register_module("to_q", LoraLinear(o.query_dim, inner, o.bias));
  to_k = register_module("to_k", LoraLinear(kv, inner, o.bias));
  to_v = register_module("to_v", LoraLinear(kv, inner, o.bias));
  out_proj = LoraLinear(inner, o.query_dim, true);
  to_out->push_back(out_proj);
  to_out->push_back(torch::nn::Dropout(0.0));
  register_module("to_out", to_out);
}

torch::Tensor AttentionImpl::forward(const torch::Tensor& input, const torch::Tensor& context) {
  const bool spatial = input.dim() == 4;
  int64_t B = input.size(0), C = 0, H = 0, W = 0;
  torch::Tensor x = input;
  if (spatial) {
    C = input.size(1), H = input.size(2), W = input.size(3);
    x = input.view({B, C, H * W}).transpose(1, 2);
  }
  if (group_norm) x = group_norm(x.transpose(1, 2)).transpose(1, 2);
  const torch::Tensor ctx = context.defined() ? context : x;
  auto heads = [&](const torch::Tensor& t) { return t.view({B, -1, o_.heads, o_.dim_head}).transpose(1, 2); };
  const torch::Tensor q = heads(to_q(x)), k = heads(to_k(ctx)), v = heads(to_v(ctx));
  torch::Tensor out = compat::attention(q, k, v).transpose(1, 2).reshape({B, -1, o_.heads * o_.dim_head});
  add_flops(4 * q.size(0) * q.size(1) * q.size(2) * k.size(2) * o_.dim_head);  // q k^T and attn v
  out = out_proj(out);
  if (spatial) out = out.transpose(1, 2).reshape({B, C, H, W});
  if (o_.residual) out = out + input;
  return out;
}

GegluImpl::GegluImpl(int64_t dim, int64_t inner) { proj = register_module("proj", LoraLinear(dim, 2 * inner)); }

torch::Tensor GegluImpl::forward(const torch::Tensor& x) {
  auto parts = proj(x).chunk(2, -1);
  return parts[0] * F::gelu(parts[1]);
}

FeedForwardImpl::FeedForwardImpl(int64_t dim, int64_t mult) {
  geglu = Geglu(dim, dim * mult);
  out = LoraLinear(dim * mult, dim);
  net->push_back(geglu);
  net->push_back(torch::nn::Dropout(0.0));
  net->push_back(out);
  register_module("net", net);
}

torch::Tensor FeedForwardImpl::forward(const torch::Tensor& x) { return out(geglu(x)); }

TransformerBlockImpl::TransformerBlockImpl(int64_t dim, int64_t heads, int64_t dim_head, int64_t cross_dim) {
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim}).eps(1e-5)));
  attn1 = register_module("attn1", Attention(AttentionOptions{dim, 0, heads, dim_head, false, 0, 1e-6, false}));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim}).eps(1e-5)));
  attn2 = register_module("attn2", Attention(AttentionOptions{dim, cross_dim, heads, dim_head, false, 0, 1e-6, false}));
  norm3 = register_module("norm3", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim}).eps(1e-5)));
  ff = register_module("ff", FeedForward(dim));
}

torch::Tensor TransformerBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& context,
                                            const torch::Tensor& query_codes) {
  torch::Tensor h = attn1(norm1(x)) + x;
  h = attn2(query_codes.defined() ? norm2(h) + query_codes : norm2(h), context) + h;
  return ff(norm3(h)) + h;
}

Transformer2DImpl::Transformer2DImpl(int64_t c, int64_t heads, int64_t cross_dim, int64_t groups, bool query_positions)
    : query_positions_(query_positions) {
  norm = register_module("norm", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, c).eps(1e-6)));
  proj_in = register_module("proj_in", LoraConv2d(c, c, 1, 1, 0));
  block = TransformerBlock(c, heads, c / heads, cross_dim);
  transformer_blocks->push_back(block);
  register_module("transformer_blocks", transformer_blocks);
  proj_out = register_module("proj_out", LoraConv2d(c, c, 1, 1, 0));
}

torch::Tensor Transformer2DImpl::forward(const torch::Tensor& x, const torch::Tensor& context) {
  const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3);
  torch::Tensor h = proj_in(norm(x));
  h = h.permute({0, 2, 3, 1}).reshape({B, H * W, C});
  h = block(h, context, query_positions_ ? position_codes(H, W, C, h.options()).unsqueeze(0) : torch::Tensor());
  h = h.reshape({B, H, W, C}).permute({0, 3, 1, 2}).contiguous();
  return proj_out(h) + x;
}

torch::Tensor position_codes(int64_t h, int64_t w, int64_t c, const torch::TensorOptions& opts) {
  // Coordinates are fractions of the grid ((i + 0.5) / n), so a query of the 8x8 level and a
  // token of the 2x2 prompt feature map at the same place in the image get similar codes.
  const int64_t half = c / 2, quarter = std::max<int64_t>(1, half / 2);
  const torch::Tensor freq =
      torch::exp(torch::arange(quarter, opts) * (std::log(16.0) / static_cast<double>(quarter)));  // 1 .. 16
  auto axis = [&](int64_t n) {
    const torch::Tensor u = (torch::arange(n, opts) + 0.5) / static_cast<double>(n);
    const torch::Tensor a = u.unsqueeze(1) * freq.unsqueeze(0) * 3.14159265;
    return torch::cat({torch::sin(a), torch::cos(a)}, 1)
        .narrow(1, 0, std::min<int64_t>(half, 2 * quarter));  // [n, <= half]
  };
  const torch::Tensor ry = axis(h), rx = axis(w);
  torch::Tensor pe = torch::zeros({h, w, c}, opts);
  pe.narrow(2, 0, ry.size(1)).copy_(ry.unsqueeze(1).expand({h, w, ry.size(1)}));
  pe.narrow(2, half, rx.size(1)).copy_(rx.unsqueeze(0).expand({h, w, rx.size(1)}));
  return pe.view({h * w, c});
}

torch::Tensor timestep_embedding(const torch::Tensor& t, int64_t dim) {
  const int64_t half = dim / 2;
  torch::Tensor exponent =
      -std::log(10000.0) * torch::arange(0, half, t.options().dtype(torch::kFloat)) / static_cast<double>(half);
  torch::Tensor emb = t.to(torch::kFloat).unsqueeze(1) * torch::exp(exponent).unsqueeze(0);
  return torch::cat({torch::cos(emb), torch::sin(emb)}, 1);
}

}  // namespace dul
