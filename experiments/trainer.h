// `dul train`: the DiffusionUavLoc method (experiments/method_task.h) on the generic training
// loop (core/train/loop.h), assembled from an experiment config: the `train:` section sets the
// loop, `optim:` / `sched:` its optimizer and schedule, `hooks:` checkpointing, logging,
// TensorBoard, validation and timing.
//
// Run folder: <run.output_dir>/<run.name>/<timestamp>/ (core/train/run_folder.h). `--resume
// auto` continues the newest run of that name from its last complete checkpoint; `--resume
// PATH` takes a run folder or a checkpoint folder.
#pragma once

#include <string>
#include <vector>

#include "core/train/loop.h"
#include "experiments/experiment_config.h"

namespace dul {

struct TrainInvocation {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string command_line;
  std::string resume;  // "", "auto", or a path
};

TrainResult run_training(const ResolvedConfig& rc, const TrainInvocation& inv);

}  // namespace dul
