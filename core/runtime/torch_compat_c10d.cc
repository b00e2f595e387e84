#include "core/runtime/torch_compat_c10d.h"

#ifdef USE_C10D_NCCL
#if __has_include(<torch/csrc/distributed/c10d/nccl2/ProcessGroupNCCL.hpp>)
#include <torch/csrc/distributed/c10d/nccl2/ProcessGroupNCCL.hpp>
#define DUL_NCCL_GROUP c10d::nccl2::ProcessGroupNCCL
#define DUL_NCCL_LAZY_INIT 1
#else
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#define DUL_NCCL_GROUP c10d::ProcessGroupNCCL
#define DUL_NCCL_LAZY_INIT 0
#endif
#endif

#include "core/error.h"

namespace dul::compat {

c10::intrusive_ptr<C10dGroup> make_nccl_group(const c10::intrusive_ptr<c10d::Store>& store, int rank, int world,
                                              std::chrono::milliseconds timeout) {
#ifdef USE_C10D_NCCL
  auto opts = DUL_NCCL_GROUP::Options::create();
  opts->timeout = timeout;
#if DUL_NCCL_LAZY_INIT
  opts->lazy_init = true;
#endif
  return c10::make_intrusive<DUL_NCCL_GROUP>(store, rank, world, opts);
#else
  (void)store, (void)rank, (void)world, (void)timeout;
  throw Error("distributed: this LibTorch has no NCCL; use backend gloo");
#endif
}

}  // namespace dul::compat
