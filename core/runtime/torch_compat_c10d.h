// c10d's NCCL group across LibTorch versions (part of core/torch_compat: every version difference
// lives there). Apart from torch_compat.h because it needs c10d's headers, which only the
// distributed training's translation unit includes.
#pragma once

#include <chrono>

#include <torch/csrc/distributed/c10d/Store.hpp>

#include "core/runtime/torch_compat.h"

// The group's class, complete (torch_compat.h only declares it).
#if DUL_TORCH_AT_LEAST(2, 0)
#include <torch/csrc/distributed/c10d/Backend.hpp>
#else
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#endif

namespace dul::compat {

// An NCCL process group of `world` ranks over `store`. 1.x and 2.x up to 2.15 have
// c10d::ProcessGroupNCCL; the PyPI wheel's 2.16 replaced it by c10d::nccl2::ProcessGroupNCCL
// (nccl2/ProcessGroupNCCL.hpp, options c10d::NCCLOptions), whose communicator is made when a
// device is bound unless `lazy_init` asks for the first collective: dul asks for that, which is
// what the older group did. Throws dul::Error where the LibTorch has no NCCL.
c10::intrusive_ptr<C10dGroup> make_nccl_group(const c10::intrusive_ptr<c10d::Store>& store, int rank, int world,
                                              std::chrono::milliseconds timeout);

}  // namespace dul::compat
