// The root schema of an experiment config (configs/base.yaml and everything that inherits it).
// Each section is an options struct or a component; components validate their own keys
// against their plugin's schema, so a resolved config is fully checked before a run starts.
#pragma once

#include <string>
#include <vector>

#include "core/config/component.h"
#include "core/config/fields.h"
#include "experiments/contrastive_options.h"
#include "experiments/priors_run.h"
#include "experiments/stand_in_weights_options.h"
#include "experiments/train_options.h"
#include "modules/model_options.h"
#include "retrieval/eval_options.h"

namespace dul {

struct RunOptions {
  std::string name = "default";  // run folder: <output_dir>/<name>/<timestamp>/
  std::string output_dir = "runs";
  int64_t seed = 0;
  int threads = 0;                // 0: every core (LibTorch would start with one)
  std::string device = "auto";    // auto | cpu | cuda | cuda:N
  std::string dtype = "float32";  // parameter dtype: float32 | float64
  std::string log_level = "info";

  template <class V>
  void visit(V& v) {
    v("name", name, "run name; the run folder is <output_dir>/<name>/<timestamp>");
    v("output_dir", output_dir, "folder that holds the run folders");
    v("seed", seed, "seed of every random generator of the run");
    v("threads", threads, "CPU threads for LibTorch and OpenCV; 0 uses every core");
    v("device", device, "auto, cpu, cuda or cuda:N");
    v("dtype", dtype, "parameter dtype: float32 or float64");
    v("log_level", log_level, "trace, debug, info, warn, error or off");
  }
  void validate() const;
};

// The method's loss terms and the trainer's standard hooks.
ComponentMap default_losses();
ComponentList default_hooks();

struct ExperimentConfig {
  RunOptions run;
  TaskKind task = TaskKind::Method;
  ComponentConfig data{"dataset", "none", /*can_be_none=*/true};
  ComponentConfig render{"renderer", "ortho_layered"};
  PriorsConfig priors;
  ModelConfig model;
  ComponentConfig optim{"optimizer", "adamw"};
  ComponentConfig sched{"scheduler", "cosine"};
  TrainOptions train;
  ComponentMap losses = default_losses();
  ComponentList hooks = default_hooks();
  DatasetEvalOptions eval;
  VaePretrainOptions vae_pretrain;
  PromptEncoderPretrainOptions prompt_encoder_pretrain;
  ContrastiveOptions contrastive;

  template <class V>
  void visit(V& v) {
    v("run", run, "run identity, seed and runtime");
    v("task", task, "what dul train trains: method (DiffusionUavLoc) or contrastive (the field's standard baseline)");
    v("data", data, "the benchmark (or synthetic world) to train and evaluate on");
    v("render", render, "stage 1: the visual prompt renderer");
    v("priors", priors, "the structural priors' sources");
    v("model", model, "the model's components");
    v("optim", optim, "optimizer of the trainable parameters");
    v("sched", sched, "learning-rate schedule");
    v("train", train, "the training loop");
    v("losses", losses, "loss terms by name (type defaults to the name; `none` switches one off)");
    v("hooks", hooks, "trainer hooks, in order");
    v("eval", eval, "evaluation: descriptors and the metric (dul eval, select-t, descriptors)");
    v("vae_pretrain", vae_pretrain, "synthetic worlds: the self-supervised VAE stand-in for SD's pretrained VAE");
    v("prompt_encoder_pretrain", prompt_encoder_pretrain,
      "synthetic worlds: the stand-in for the prompt encoder's ImageNet weights");
    v("contrastive", contrastive, "task: contrastive: the shared-encoder InfoNCE baseline (Sample4Geo's recipe)");
  }
};

struct ResolvedConfig {
  ConfigNode tree;              // merged file tree with overrides (locations kept)
  ExperimentConfig config;      // validated
  ConfigNode resolved() const;  // every key, defaults filled in
};

// Loads, merges `_base_`s, applies overrides and validates. Throws ConfigError.
ResolvedConfig resolve_experiment(const std::string& path, const std::vector<std::string>& overrides);

}  // namespace dul
