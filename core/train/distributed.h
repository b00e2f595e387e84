// Data-parallel training over torch's c10d process groups: ProcessGroupGloo on CPU, NCCL where
// the user's LibTorch has CUDA. Ranks meet through a TCPStore at MASTER_ADDR:MASTER_PORT and
// read RANK, WORLD_SIZE and LOCAL_RANK from the environment, as torchrun and Slurm-style
// launchers set them (docs/scale-out.md: where the store lives under torchrun). Without
// WORLD_SIZE (or with 1) everything is a no-op.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <torch/types.h>

namespace dul {

struct DistEnv {
  int rank = 0, world = 1, local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  // Under torchrun with DUL_TORCHRUN_STORE=agent: the agent hosts the store, every rank is a
  // client under this prefix. Empty: rank 0 hosts it (dul --nproc, Slurm, hand-set variables,
  // torchrun by default, one port above the agent's).
  std::string agent_store_prefix;
  static DistEnv from_environment();  // throws Error for inconsistent values
};

class Distributed {
 public:
  // backend: "auto" (nccl on CUDA, gloo otherwise), "gloo" or "nccl". One rank makes no process
  // group unless `even_alone` (the GPU check runs NCCL with one rank).
  Distributed(const DistEnv& env, const std::string& backend, double timeout_s, bool even_alone = false);
  ~Distributed();
  int rank() const { return env_.rank; }
  int world() const { return env_.world; }
  bool active() const { return impl_ != nullptr; }
  bool is_main() const { return env_.rank == 0; }
  // Averages the gradients of `params` over the ranks (one flattened all-reduce).
  void average_gradients(const std::vector<torch::Tensor>& params);
  // Sum over ranks of a small tensor (losses, counts).
  torch::Tensor all_reduce_sum(torch::Tensor t);
  void broadcast(std::vector<torch::Tensor> tensors, int root = 0);
  void barrier();
  // Rank 0's `value` on every rank (through the store); `value` itself without distribution.
  std::string share(const std::string& key, const std::string& value);

 private:
  struct Impl;
  DistEnv env_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dul
