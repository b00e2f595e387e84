#include "core/runtime/torch_compat.h"

#include <cmath>

#include <ATen/Context.h>
#include <ATen/autocast_mode.h>
#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef DUL_TORCH_CUDA
#include <c10/cuda/CUDACachingAllocator.h>
#endif

namespace dul::compat {

void set_cuda_autocast(bool enabled, c10::ScalarType dtype) {
#if DUL_TORCH_AT_LEAST(2, 4)
  at::autocast::set_autocast_enabled(at::kCUDA, enabled);
  if (enabled) at::autocast::set_autocast_dtype(at::kCUDA, dtype);
#else
  at::autocast::set_enabled(enabled);
  if (enabled) at::autocast::set_autocast_gpu_dtype(dtype);
#endif
  if (!enabled) at::autocast::clear_cache();
}

namespace {

// Overload resolution picks the first where the field exists (the int argument prefers it).
template <class Options>
auto set_no_libuv(Options& o, int) -> decltype(o.useLibUV = false, void()) {
  o.useLibUV = false;
}
template <class Options>
void set_no_libuv(Options&, long) {}

OneDnnConvCheck run_onednn_conv_check() {
  OneDnnConvCheck c;
  c.available = at::globalContext().userEnabledMkldnn() && at::hasMKLDNN();
  if (!c.available) return c;
  torch::AutoGradMode grad(true);
  // Deterministic inputs that leave the global random generator alone.
  auto wave = [](std::vector<int64_t> shape, double step) {
    int64_t n = 1;
    for (auto d : shape) n *= d;
    return torch::sin(torch::arange(n, torch::kFloat) * step).reshape(shape);
  };
  const torch::Tensor w = wave({4, 32, 3, 3}, 0.11) * 0.1, go = wave({1, 4, 32, 32}, 0.53);
  auto input_grad = [&] {
    torch::Tensor x = wave({1, 32, 32, 32}, 0.37).requires_grad_();
    torch::conv2d(x, w, {}, 1, 1).backward(go);
    return x.grad();
  };
  const torch::Tensor with = input_grad();
  at::globalContext().setUserEnabledMkldnn(false);
  const torch::Tensor without = input_grad();
  c.max_error = (with - without).abs().max().nan_to_num(1e30).item<double>();
  c.passed = c.max_error <= 1e-3;
  at::globalContext().setUserEnabledMkldnn(c.passed);
  return c;
}

}  // namespace

void use_classic_tcp_store(c10d::TCPStoreOptions& options) { set_no_libuv(options, 0); }

torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
#if DUL_TORCH_AT_LEAST(2, 0)
  return at::scaled_dot_product_attention(q, k, v);
#else
  const double scale = 1.0 / std::sqrt(static_cast<double>(q.size(-1)));
  return torch::matmul(torch::softmax(torch::matmul(q, k.transpose(-1, -2)) * scale, -1), v);
#endif
}

const OneDnnConvCheck& onednn_conv_check() {
  static const OneDnnConvCheck c = run_onednn_conv_check();
  return c;
}

// Before any model is built: every process that links dul gets the same convolutions.
[[maybe_unused]] const bool kOneDnnChecked = (onednn_conv_check(), true);

#ifdef DUL_TORCH_CUDA
int64_t cuda_peak_allocated_bytes(int device) {
  const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(static_cast<c10::DeviceIndex>(device));
  // StatType::AGGREGATE, index 0 in every version; the enum moved from
  // c10::cuda::CUDACachingAllocator (1.13) to c10::CachingAllocator (the 2.16 wheel has only that).
  constexpr size_t kAggregate = 0;
  return stats.allocated_bytes[kAggregate].peak;
}
void reset_cuda_peak(int device) {
  c10::cuda::CUDACachingAllocator::resetPeakStats(static_cast<c10::DeviceIndex>(device));
}
#else
int64_t cuda_peak_allocated_bytes(int) { return -1; }
void reset_cuda_peak(int) {}
#endif

}  // namespace dul::compat
