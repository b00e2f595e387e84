// Every difference between the LibTorch versions dul builds against lives here (and in
// torch_compat_c10d.h, which needs c10d's headers): Debian 12's 1.13, Debian 13's 2.6, the
// official 2.x archives and the PyPI wheel's (2.16 with CUDA 13 checked), CPU or CUDA. The rest of
// the code uses these names and never tests TORCH_VERSION_* itself.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>

#include <c10/core/ScalarType.h>
#include <torch/types.h>
#include <torch/version.h>

#define DUL_TORCH_AT_LEAST(major, minor) \
  (TORCH_VERSION_MAJOR > (major) || (TORCH_VERSION_MAJOR == (major) && TORCH_VERSION_MINOR >= (minor)))

// c10d's collective object. In 1.x ProcessGroupGloo / ProcessGroupNCCL derive from
// c10d::ProcessGroup; from 2.0 ProcessGroup is a per-device dispatcher and they derive from
// c10d::Backend, which has the same allreduce / broadcast / barrier calls. Declared only: the
// translation unit that holds one includes the c10d headers.
namespace c10d {
struct TCPStoreOptions;
#if DUL_TORCH_AT_LEAST(2, 0)
class Backend;
#else
class ProcessGroup;
#endif
}  // namespace c10d

namespace dul::compat {

#if DUL_TORCH_AT_LEAST(2, 0)
using C10dGroup = c10d::Backend;
#else
using C10dGroup = c10d::ProcessGroup;
#endif

// Attention, softmax(q k^T / sqrt(d)) v, over [B, heads, N, d]: PyTorch's fused
// scaled_dot_product_attention where LibTorch has it (2.0 on: on the CPU a flash kernel that
// never holds the N x M score matrix, on CUDA flash or memory-efficient kernels), the explicit
// product and softmax in 1.x. The two agree to float rounding (scripts/parity.sh).
torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v);

// TCPStore's server: 2.4 made the libuv event loop the default (`useLibUV`, a field since 2.2),
// and a LibTorch built without libuv (Debian 13's) then throws "use_libuv was requested but
// PyTorch was build without libuv support". dul asks for the classic server, the only one in
// 1.x, which every build has; a handful of ranks does not need libuv's scaling.
void use_classic_tcp_store(c10d::TCPStoreOptions& options);

// The optimizers' state map is keyed by the parameter's TensorImpl: as its address printed into
// a string in 1.x (c10::guts::to_string, which 2.x removed; an ostream of the pointer is the
// same text), as the pointer itself in 2.x. Map is the optimizer's state() type.
template <class Map>
typename Map::key_type optimizer_state_key(const torch::Tensor& p) {
  using Key = typename Map::key_type;
  if constexpr (std::is_same_v<Key, std::string>) {
    std::ostringstream os;
    os << p.unsafeGetTensorImpl();
    return os.str();
  } else {
    return p.unsafeGetTensorImpl();
  }
}

// CUDA autocast on or off for this thread's forward passes (2.4 made the calls take the device
// type: set_autocast_enabled(kCUDA, ...) for 1.x's set_enabled / set_autocast_gpu_dtype).
void set_cuda_autocast(bool enabled, c10::ScalarType dtype);

// oneDNN's convolution backward, checked once when the library loads. Debian 13's LibTorch 2.6
// computes a wrong input gradient (off by 0.1-0.3, or NaN from uninitialised memory) through
// oneDNN for 3x3 convolutions with fewer than 16 output channels at 32x32 and above, which dul
// has everywhere (the latent head's 4 channels, the decoders' 3); its forward and weight
// gradients are right. The check runs such a convolution's backward with oneDNN and without,
// and where they disagree turns oneDNN off for the process (convolutions then take LibTorch's
// own im2col + BLAS path). Debian 12's 1.13 passes it.
struct OneDnnConvCheck {
  bool available = false;  // this LibTorch has oneDNN at all
  bool passed = true;      // its backward agreed with the reference path (or it is absent)
  double max_error = 0;    // the largest |difference| of the input gradients
};
const OneDnnConvCheck& onednn_conv_check();

// The CUDA caching allocator's peak of allocated bytes on `device` since the last reset, and the
// reset. Only a LibTorch built with CUDA has the allocator (CMake defines DUL_TORCH_CUDA then):
// elsewhere the peak is -1.
int64_t cuda_peak_allocated_bytes(int device);
void reset_cuda_peak(int device);

}  // namespace dul::compat
