// The one training loop of every trainer: the method's (experiments/trainer.h) and the stand-in
// pre-trainings' (experiments/stand_in_weights.h) alike. It owns what they share:
//
//   setup:   process group, device, threads, run folder, task.setup(), the optimizer and the
//            schedule from the registry over task.param_groups(), the weight average, hooks
//   resume:  task.checkpoint_tensors() and the average by name, optimizer state, the global CPU
//            RNG, the grad scaler, task.checkpoint_state(), the position in the data
//   a step:  task.fetch(accumulate); per micro-batch task.forward() under autocast, the NaN
//            guard on each named term, backward of the scaled total; a collective skip
//            decision; gradient averaging over ranks, unscaling, clipping, optimizer.step()
//   stop:    SIGINT / SIGTERM finish the step, the checkpoint hook saves, the run returns
//
// A resumed run repeats the uninterrupted one bit for bit on CPU with fixed threads, as long
// as the task draws its randomness from (seed, step) or keeps its streams in checkpoint_state().
#pragma once

#include <string>

#include "core/config/component.h"
#include "core/train/hook.h"
#include "core/train/loop_options.h"
#include "core/train/run_folder.h"
#include "core/train/task.h"

namespace dul {

struct LoopSetup {
  LoopOptions options;
  ComponentConfig optimizer{"optimizer", "adamw"};
  ComponentConfig scheduler{"scheduler", "cosine"};
  ComponentList hooks{"hook"};
  RunFolderRequest folder;
  std::string device = "auto";  // auto | cpu | cuda | cuda:N
  int threads = 0;              // > 0: LibTorch's threads (unless DUL_THREADS is set)
};

struct TrainResult {
  std::string run_dir;
  TrainState state;
  bool completed = false;  // false: stopped by a signal
  int signal = 0;
};

TrainResult run_loop(TrainTask& task, const LoopSetup& setup);

}  // namespace dul
