// dul train CFG.yaml [key.path=value ...] [--resume auto|PATH] [--nproc N]
// Exit status: 0 finished, 1 error, 128+N stopped by signal N (SIGINT 130, SIGTERM 143) after
// writing its checkpoint.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_train.h"
#include "core/runtime/log.h"
#include "core/train/rank_launcher.h"
#include "experiments/experiment_config.h"
#include "experiments/trainer.h"

namespace dul::apps {

Runner setup_train(CLI::App& sub) {
  struct Args {
    std::string config, resume;
    std::vector<std::string> overrides;
    int nproc = 0;
  };
  auto a = std::make_shared<Args>();
  sub.footer(
      "Exit status: 0 finished; 1 error (the message names the file, key or option); 128+N stopped by signal N "
      "(SIGINT 130, SIGTERM 143) after writing a checkpoint: rerun with --resume auto to continue.");
  sub.add_option("config", a->config, "experiment config (YAML)")->required();
  sub.add_option("overrides", a->overrides, "dotted overrides, e.g. optim.lr=1e-4 train.epochs=2");
  sub.add_option("--resume", a->resume,
                 "auto (the newest run of this name and seed, from its last checkpoint) or a run / checkpoint folder");
  sub.add_option("--nproc", a->nproc, "spawn N local ranks (data-parallel over c10d: Gloo on CPU, NCCL on CUDA)")
      ->check(CLI::Range(1, 1024));
  return [a] {
    if (a->nproc > 0) {
      std::vector<std::string> argv{"train", a->config};
      argv.insert(argv.end(), a->overrides.begin(), a->overrides.end());
      if (!a->resume.empty()) argv.insert(argv.end(), {"--resume", a->resume});
      return spawn_local_ranks(a->nproc, argv);
    }
    ResolvedConfig rc = resolve_experiment(a->config, a->overrides);
    TrainInvocation inv;
    inv.config_path = a->config;
    inv.overrides = a->overrides;
    inv.resume = a->resume;
    inv.command_line = "dul train " + a->config;
    for (const auto& o : a->overrides) inv.command_line += " " + o;
    if (!a->resume.empty()) inv.command_line += " --resume " + a->resume;
    const TrainResult r = run_training(rc, inv);
    fmt::print("{} at step {} (epoch {}): {}\n", r.completed ? "finished" : "stopped", r.state.step, r.state.epoch,
               r.run_dir);
    // A scheduler tells a preempted run from a finished one by this, as a shell reports a signal.
    return r.completed ? 0 : 128 + r.signal;
  };
}

const CommandSetup kTrainSetup("train", setup_train, Reach::TorchOnly);

}  // namespace dul::apps
