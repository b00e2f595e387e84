// `dul train`: the DiffusionUavLoc training run assembled from an experiment config. The loop is
// short; checkpointing, logging, TensorBoard, validation, the schedule and timing are hooks.
//
// Run folder: <run.output_dir>/<run.name>/<timestamp>/ with config.yaml (resolved), command.txt,
// environment.json (versions, threads, device, seed, world size, git revision), metrics.jsonl,
// tensorboard/, checkpoints/. `--resume auto` continues the newest run of that name from its
// last complete checkpoint; `--resume PATH` takes a run folder or a checkpoint folder.
//
// Determinism: the data order is a function of (seed, epoch), each sample's augmentation of
// (seed, epoch, index), and each step's noise and t of (seed, step), so a resumed run repeats
// the uninterrupted one bit for bit on CPU with fixed threads.
#pragma once

#include <string>
#include <vector>

#include "core/train/hook.h"
#include "experiments/experiment_config.h"

namespace dul {

struct TrainInvocation {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string command_line;
  std::string resume;  // "", "auto", or a path
};

struct TrainResult {
  std::string run_dir;
  TrainState state;
  bool completed = false;  // false: stopped by a signal
  int signal = 0;
};

TrainResult run_training(const ResolvedConfig& rc, const TrainInvocation& inv);

// `dul train --nproc N`: N local ranks of this same command, with the torchrun environment.
int spawn_local_ranks(int nproc, const std::vector<std::string>& argv_without_nproc);

}  // namespace dul
