// Process-wide runtime settings: thread counts, device and dtype selection.
#pragma once

#include <string>

#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

namespace dul {

// Sets LibTorch's intra-op threads (Debian's LibTorch starts with one) and OpenCV's threads.
// requested <= 0 means every core of the machine (or DUL_THREADS when set). Returns the count.
int configure_threads(int requested);

// "auto" (CUDA when this LibTorch has it and a GPU is visible, else CPU), "cpu", "cuda", "cuda:N".
// Throws ConfigError-style Error for an unknown spec or CUDA that is not available.
c10::Device resolve_device(const std::string& spec);

// "float32" | "float16" | "bfloat16" | "float64".
c10::ScalarType parse_float_dtype(const std::string& name);

// The kernel family OpenBLAS runs (openblas_get_corename: "Cooperlake", "Haswell", ...), with
// "(OPENBLAS_CORETYPE)" when that variable forced it; "not OpenBLAS" when LibTorch's BLAS is
// another. A forced older family costs the matrix products: sd15's forward pass ran 1.2x slower
// with Haswell's than with the detected Cooperlake's kernels (docs/performance.md).
std::string blas_core();

// One line: LibTorch version, threads, BLAS-relevant facts, CUDA availability.
std::string runtime_summary();

}  // namespace dul
