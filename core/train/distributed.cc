#include "core/train/distributed.h"

#include <chrono>
#include <cstdlib>

#include <torch/cuda.h>
#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "core/error.h"
#include "core/runtime/env_switch.h"
#include "core/runtime/log.h"
#include "core/runtime/torch_compat.h"
#include "core/runtime/torch_compat_c10d.h"

namespace dul {

namespace {
// torchrun's and Slurm's numbers, each in its range (core/runtime/env_switch.h names a bad one).
int env_int(const char* name, int fallback, int lo, int hi) {
  return static_cast<int>(env_integer(name, fallback, lo, hi));
}
}  // namespace

DistEnv DistEnv::from_environment() {
  DistEnv e;
  e.world = env_int("WORLD_SIZE", 1, 1, 1 << 20);
  e.rank = env_int("RANK", 0, 0, (1 << 20) - 1);
  e.local_rank = env_int("LOCAL_RANK", e.rank, 0, (1 << 20) - 1);
  if (const char* a = std::getenv("MASTER_ADDR"); a && *a) e.master_addr = a;
  e.master_port = env_int("MASTER_PORT", 29500, 1, 65535);
  // Under torchrun, its agent on node rank 0 already serves a store at MASTER_ADDR:MASTER_PORT.
  // DUL_TORCHRUN_STORE=agent joins it as every worker of torch.distributed's env:// does (all
  // ranks clients; the restart count's prefix keeps a restarted attempt's keys apart). That needs
  // the agent's TCPStore protocol: LibTorch 1.13's client and torch 2.16's libuv server do not
  // understand each other. So the default, own, has rank 0 serve a store of dul's own at the next
  // port, which any torchrun leaves free (rank 0 runs on MASTER_ADDR's node).
  if (const char* a = std::getenv("TORCHELASTIC_USE_AGENT_STORE"); a && std::string(a) == "True") {
    const char* m = std::getenv("DUL_TORCHRUN_STORE");
    const std::string mode = m && *m ? m : "own";
    if (mode == "agent")
      e.agent_store_prefix = "/worker/attempt_" + std::to_string(env_int("TORCHELASTIC_RESTART_COUNT", 0, 0, 1000000));
    else if (mode == "own" && e.master_port < 65535)
      e.master_port += 1;
    else if (mode == "own")
      throw Error("distributed: MASTER_PORT 65535 leaves no port above it for dul's store (DUL_TORCHRUN_STORE=own)");
    else
      throw Error("environment variable DUL_TORCHRUN_STORE='" + mode + "': expected own or agent");
  }
  if (e.world < 1 || e.rank < 0 || e.rank >= e.world)
    throw Error("distributed: RANK " + std::to_string(e.rank) + " is not in [0, WORLD_SIZE=" + std::to_string(e.world) +
                ")");
  return e;
}

struct Distributed::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<compat::C10dGroup> pg;
};

Distributed::Distributed(const DistEnv& env, const std::string& backend, double timeout_s, bool even_alone)
    : env_(env) {
  if (env_.world <= 1 && !even_alone) return;
  impl_ = std::make_unique<Impl>();
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  c10d::TCPStoreOptions so;
  so.port = static_cast<std::uint16_t>(env_.master_port);
  so.isServer = env_.rank == 0 && env_.agent_store_prefix.empty();
  so.numWorkers = static_cast<std::size_t>(env_.world);
  so.timeout = timeout;
  compat::use_classic_tcp_store(so);
  impl_->store = c10::make_intrusive<c10d::TCPStore>(env_.master_addr, so);
  if (!env_.agent_store_prefix.empty())
    impl_->store = c10::make_intrusive<c10d::PrefixStore>(env_.agent_store_prefix, impl_->store);
  const bool nccl = backend == "nccl" || (backend == "auto" && torch::cuda::is_available());
  if (nccl) {
    impl_->pg = compat::make_nccl_group(impl_->store, env_.rank, env_.world, timeout);
  } else {
    auto opts = c10d::ProcessGroupGloo::Options::create(timeout);
    opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(env_.master_addr));
    impl_->pg = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, env_.rank, env_.world, opts);
  }
  spdlog::info("distributed: rank {} of {} ({} over {}:{})", env_.rank, env_.world, nccl ? "nccl" : "gloo",
               env_.master_addr, env_.master_port);
}

Distributed::~Distributed() = default;

void Distributed::average_gradients(const std::vector<torch::Tensor>& params) {
  if (!active()) return;
  std::vector<torch::Tensor> grads;
  for (const auto& p : params) grads.push_back(p.grad().defined() ? p.grad() : torch::zeros_like(p));
  std::vector<torch::Tensor> flat{torch::cat([&] {
    std::vector<torch::Tensor> v;
    for (auto& g : grads) v.push_back(g.reshape({-1}));
    return v;
  }())};
  impl_->pg->allreduce(flat)->wait();
  flat[0].div_(env_.world);
  int64_t offset = 0;
  torch::NoGradGuard ng;
  for (size_t i = 0; i < params.size(); ++i) {
    const int64_t n = grads[i].numel();
    torch::Tensor g = flat[0].slice(0, offset, offset + n).view(grads[i].sizes());
    if (params[i].grad().defined())
      params[i].mutable_grad().copy_(g);
    else
      params[i].mutable_grad() = g.clone();
    offset += n;
  }
}

torch::Tensor Distributed::all_reduce_sum(torch::Tensor t) {
  if (!active()) return t;
  std::vector<torch::Tensor> v{t.contiguous()};
  impl_->pg->allreduce(v)->wait();
  return v[0];
}

void Distributed::broadcast(std::vector<torch::Tensor> tensors, int root) {
  if (!active()) return;
  for (auto& t : tensors) {
    std::vector<torch::Tensor> v{t};
    c10d::BroadcastOptions o;
    o.rootRank = root;
    impl_->pg->broadcast(v, o)->wait();
  }
}

std::string Distributed::share(const std::string& key, const std::string& value) {
  if (!active()) return value;
  const std::string k = "dul/" + key;
  if (is_main()) impl_->store->set(k, std::vector<uint8_t>(value.begin(), value.end()));
  const std::vector<uint8_t> v = impl_->store->get(k);
  return std::string(v.begin(), v.end());
}

void Distributed::barrier() {
  if (active()) impl_->pg->barrier()->wait();
}

}  // namespace dul
