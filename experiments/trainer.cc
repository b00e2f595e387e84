#include "experiments/trainer.h"

#include <filesystem>

#include "core/config/yaml_io.h"
#include "experiments/contrastive_task.h"
#include "experiments/method_task.h"

namespace dul {

TrainResult run_training(const ResolvedConfig& rc, const TrainInvocation& inv) {
  const ExperimentConfig& cfg = rc.config;
  LoopSetup s;
  s.options = cfg.train;
  s.optimizer = cfg.optim;
  s.scheduler = cfg.sched;
  s.hooks = cfg.hooks;
  s.device = cfg.run.device;
  s.threads = cfg.run.threads;
  s.folder.base = (std::filesystem::path(cfg.run.output_dir) / cfg.run.name).string();
  s.folder.resume = inv.resume;
  s.folder.config_yaml = emit_yaml(rc.resolved());
  s.folder.command_line = inv.command_line;
  s.folder.environment = {{"seed", cfg.run.seed}};
  const auto task = cfg.task == TaskKind::Contrastive ? make_contrastive_task(cfg) : make_method_task(cfg);
  return run_loop(*task, s);
}

}  // namespace dul
