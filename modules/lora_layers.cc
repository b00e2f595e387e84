#include "modules/lora_layers.h"

#include <cmath>

#include <ATen/Context.h>
#include <ATen/Functions.h>
#include <torch/nn/functional.h>
#include <torch/nn/init.h>

#include "core/runtime/flops.h"

namespace dul {

namespace F = torch::nn::functional;

namespace {
// A parameter-only child so that adapter weights are named "<layer>.lora_A.weight".
struct Holder : torch::nn::Module {
  torch::Tensor w;
  explicit Holder(torch::Tensor t) { w = register_parameter("weight", std::move(t)); }
};

// LibTorch sends the convolution of one image to its single-threaded im2col path whenever the
// input holds at most 20,480 values, which is every convolution of sd15's 1280-channel 4 x 4
// level; oneDNN does those about twice as fast (timed in docs/performance.md). So a CPU float32
// image goes to oneDNN directly when
// the weight has at least 1 M values (sd15's sizes), and only where oneDNN is on (it is turned
// off where its backward fails the check of core/runtime/torch_compat.h). Smaller layers, the tiny
// preset's among them, keep LibTorch's choice and so their numbers, bit for bit.
torch::Tensor conv2d(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b, int64_t stride,
                     int64_t padding) {
  const bool one_large = x.dim() == 4 && x.size(0) == 1 && w.numel() >= (int64_t{1} << 20) && x.device().is_cpu() &&
                         x.scalar_type() == torch::kFloat && w.scalar_type() == torch::kFloat;
  if (one_large && at::hasMKLDNN() && at::globalContext().userEnabledMkldnn())
    return at::mkldnn_convolution(x.contiguous(), w,
                                  b.defined() ? c10::optional<at::Tensor>(b) : c10::optional<at::Tensor>(),
                                  {padding, padding}, {stride, stride}, {1, 1}, 1);
  return F::conv2d(x, w, F::Conv2dFuncOptions().bias(b).stride(stride).padding(padding));
}
}  // namespace

LoraLinearImpl::LoraLinearImpl(int64_t in, int64_t out, bool with_bias) {
  weight = register_parameter("weight", torch::empty({out, in}));
  // PyTorch's nn.Linear initialisation.
  torch::nn::init::kaiming_uniform_(weight, std::sqrt(5.0));
  if (with_bias) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(in));
    bias = register_parameter("bias", torch::empty({out}).uniform_(-bound, bound));
  }
}

torch::Tensor LoraLinearImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = F::linear(x, weight, bias);
  add_flops(2 * y.numel() * weight.size(1));
  if (lora_A_.defined() && !merged_) {
    torch::Tensor h =
        dropout_ > 0 && is_training() ? F::dropout(x, F::DropoutFuncOptions().p(dropout_).training(true)) : x;
    y = y + F::linear(F::linear(h, lora_A_), lora_B_) * scale_;
  }
  return y;
}

void LoraLinearImpl::enable_lora(const LoraSpec& s) {
  if (lora_A_.defined()) return;
  const int64_t in = weight.size(1), out = weight.size(0);
  torch::Tensor a = torch::empty({s.rank, in}, weight.options());
  torch::nn::init::kaiming_uniform_(a, std::sqrt(5.0));
  a_mod_ = register_module("lora_A", std::make_shared<Holder>(a));
  b_mod_ = register_module("lora_B", std::make_shared<Holder>(torch::zeros({out, s.rank}, weight.options())));
  lora_A_ = a_mod_->named_parameters()["weight"];
  lora_B_ = b_mod_->named_parameters()["weight"];
  scale_ = s.alpha / static_cast<double>(s.rank);
  dropout_ = s.dropout;
}

torch::Tensor LoraLinearImpl::delta() const { return torch::mm(lora_B_, lora_A_) * scale_; }

void LoraLinearImpl::merge() {
  if (!lora_A_.defined() || merged_) return;
  torch::NoGradGuard ng;
  weight.add_(delta());
  merged_ = true;
}

void LoraLinearImpl::unmerge() {
  if (!lora_A_.defined() || !merged_) return;
  torch::NoGradGuard ng;
  weight.sub_(delta());
  merged_ = false;
}

LoraConv2dImpl::LoraConv2dImpl(int64_t in, int64_t out, int64_t k, int64_t stride, int64_t padding, bool with_bias)
    : stride_(stride), padding_(padding) {
  weight = register_parameter("weight", torch::empty({out, in, k, k}));
  torch::nn::init::kaiming_uniform_(weight, std::sqrt(5.0));
  if (with_bias) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(in * k * k));
    bias = register_parameter("bias", torch::empty({out}).uniform_(-bound, bound));
  }
}

torch::Tensor LoraConv2dImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = conv2d(x, weight, bias, stride_, padding_);
  add_flops(2 * y.numel() * weight.size(1) * weight.size(2) * weight.size(3));
  if (lora_A_.defined() && !merged_) {
    torch::Tensor h =
        dropout_ > 0 && is_training() ? F::dropout(x, F::DropoutFuncOptions().p(dropout_).training(true)) : x;
    h = F::conv2d(h, lora_A_, F::Conv2dFuncOptions().stride(stride_).padding(padding_));
    y = y + F::conv2d(h, lora_B_) * scale_;
  }
  return y;
}

void LoraConv2dImpl::enable_lora(const LoraSpec& s) {
  if (lora_A_.defined()) return;
  const int64_t out = weight.size(0), in = weight.size(1), k = weight.size(2);
  torch::Tensor a = torch::empty({s.rank, in, k, k}, weight.options());
  torch::nn::init::kaiming_uniform_(a, std::sqrt(5.0));
  a_mod_ = register_module("lora_A", std::make_shared<Holder>(a));
  b_mod_ = register_module("lora_B", std::make_shared<Holder>(torch::zeros({out, s.rank, 1, 1}, weight.options())));
  lora_A_ = a_mod_->named_parameters()["weight"];
  lora_B_ = b_mod_->named_parameters()["weight"];
  scale_ = s.alpha / static_cast<double>(s.rank);
  dropout_ = s.dropout;
}

torch::Tensor LoraConv2dImpl::delta() const {
  // B (out x r x 1 x 1) composed with A (r x in x k x k) is one k x k kernel.
  const auto B = lora_B_.flatten(1);  // [out, r]
  const auto A = lora_A_.flatten(1);  // [r, in*k*k]
  return torch::mm(B, A).view(weight.sizes()) * scale_;
}

void LoraConv2dImpl::merge() {
  if (!lora_A_.defined() || merged_) return;
  torch::NoGradGuard ng;
  weight.add_(delta());
  merged_ = true;
}

void LoraConv2dImpl::unmerge() {
  if (!lora_A_.defined() || !merged_) return;
  torch::NoGradGuard ng;
  weight.sub_(delta());
  merged_ = false;
}

}  // namespace dul
