#include "core/runtime/runtime.h"

#include <dlfcn.h>

#include <cstdlib>
#include <thread>

#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <torch/cuda.h>
#include <torch/version.h>
#include <opencv2/core.hpp>

#include "core/error.h"
#include "core/runtime/denormals.h"
#include "core/runtime/env_switch.h"
#include "core/runtime/memory_policy.h"
#include "core/runtime/torch_compat.h"

namespace dul {

int configure_threads(int requested) {
  // More than 4 threads a core only slows every op down; 100000 of them hang the process.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int most = 4 * cores;
  if (requested > most)
    throw ConfigError(
        fmt::format("threads {} (--threads or run.threads): more than 4 per core of this machine's {} (at most {})",
                    requested, cores, most));
  int n = requested;
  if (n <= 0) n = static_cast<int>(env_integer("DUL_THREADS", 0, 0, most));
  if (n <= 0) n = cores;
  at::set_num_threads(n);
  cv::setNumThreads(n);
  return n;
}

c10::Device resolve_device(const std::string& spec) {
  if (spec == "auto") return torch::cuda::is_available() ? c10::Device(c10::kCUDA, 0) : c10::Device(c10::kCPU);
  if (spec == "cpu") return c10::Device(c10::kCPU);
  if (spec.rfind("cuda", 0) == 0) {
    if (!torch::cuda::is_available())
      throw Error("device '" + spec + "' requested but this LibTorch has no CUDA or no GPU is visible");
    int index = 0;
    if (spec.size() > 4) {
      if (spec[4] != ':' || spec.size() == 5) throw Error("bad device '" + spec + "' (cuda or cuda:N)");
      index = std::atoi(spec.c_str() + 5);
    }
    if (index >= static_cast<int>(torch::cuda::device_count()))
      throw Error("device '" + spec + "' requested but only " + std::to_string(torch::cuda::device_count()) +
                  " GPUs are visible");
    return c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(index));
  }
  throw Error("unknown device '" + spec + "' (auto, cpu, cuda, cuda:N)");
}

c10::ScalarType parse_float_dtype(const std::string& name) {
  if (name == "float32") return c10::kFloat;
  if (name == "float16") return c10::kHalf;
  if (name == "bfloat16") return c10::kBFloat16;
  if (name == "float64") return c10::kDouble;
  throw Error("unknown dtype '" + name + "' (float32, float16, bfloat16, float64)");
}

std::string blas_core() {
  // Looked up at run time: LibTorch reaches OpenBLAS through Debian's libblas.so.3 alternative.
  using CoreName = char* (*)();
  const auto name = reinterpret_cast<CoreName>(::dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  if (!name) return "not OpenBLAS";
  const char* forced = std::getenv("OPENBLAS_CORETYPE");
  return std::string(name()) + (forced && *forced ? " (OPENBLAS_CORETYPE)" : "");
}

std::string runtime_summary() {
  const compat::OneDnnConvCheck& onednn = compat::onednn_conv_check();
  const char* blas_timeout = std::getenv("OPENBLAS_THREAD_TIMEOUT");
  return fmt::format(
      "LibTorch {}, {} intra-op threads, CUDA {}, oneDNN convolutions {}, freed memory {}, heap huge pages {}, "
      "OpenBLAS kernels {}, OPENBLAS_THREAD_TIMEOUT {}, subnormals {}",
      TORCH_VERSION, at::get_num_threads(),
      torch::cuda::is_available() ? fmt::format("yes ({} GPUs)", torch::cuda::device_count()) : std::string("no"),
      !onednn.available ? std::string("absent")
      : onednn.passed   ? std::string("on")
                        : fmt::format("off (their backward failed dul's check by {:.3g})", onednn.max_error),
      keeps_freed_memory() ? "kept for reuse" : "returned to the system (DUL_KEEP_FREED_MEMORY=0)", heap_huge_pages(),
      blas_core(),
      blas_timeout ? std::string(blas_timeout) : std::string("unset (OpenBLAS's 28; the dul router sets 12)"),
      flushes_denormals() ? "flushed to zero" : "kept (DUL_FLUSH_DENORMALS=0)");
}

}  // namespace dul
