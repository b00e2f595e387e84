// The demo's data, made here: the synthetic world, its priors and its stage-1 prompts, each step
// resumable (the world is complete or absent; priors and prompts skip what exists). `dul demo`
// and `dul sweep` (sweeps with a synthetic_world) share it.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "experiments/experiment_config.h"
#include "experiments/priors_run.h"
#include "experiments/render_dataset.h"

namespace dul {

struct SyntheticDataOptions {
  std::string synth = "builtin:configs/synth/demo.yaml";  // synth options file
  bool colmap = false;                                    // stage 1 from COLMAP instead of the known poses
  int colmap_view_size = 384;  // COLMAP reads the views rendered again at this size (0: the world's own)
  int jobs = 0;                // 0: every core
  // Without --colmap, also the two other conditions' prompts (docs/stage1.md): the world's own
  // frame (<prompts_root>_truth: an upper bound) and the reconstruction turned north-up by the
  // flight logs (<prompts_root>_flight_log).
  bool other_conditions = false;
};

// The prompts folder of another stage-1 condition beside the default one.
std::string condition_prompts_root(const std::string& prompts_root, const std::string& condition);

struct SyntheticDataResult {
  PriorsSummary priors;
  RenderDatasetSummary render;
  std::map<std::string, RenderDatasetSummary> conditions;  // "truth", "flight_log" (other_conditions)
  int stage1_views = 0;                                    // views rendered for COLMAP this run
  double world_s = 0, priors_s = 0, render_s = 0;
};

// Writes the world to cfg.data.root, the priors to cfg.data.priors_root and the prompts (through
// cfg.render) to cfg.data.prompts_root.
SyntheticDataResult prepare_synthetic_data(const ExperimentConfig& cfg, const SyntheticDataOptions& o);

// The VAE stand-in (experiments/stand_in_weights.h) for a config whose model.vae has no weights:
// trained once into `dir` (reused after), returned as the overrides that point the config at it.
// None when the config names VAE weights of its own.
std::vector<std::string> synthetic_vae_overrides(const ExperimentConfig& cfg, const std::string& dir);
// The same for the prompt encoder's stand-in (cfg must already carry the VAE's overrides).
std::vector<std::string> synthetic_prompt_encoder_overrides(const ExperimentConfig& cfg, const std::string& dir);

// One row per place: which geometry and which rendering path gave its visual prompt; and the
// number of places per path, over every prompt on disk (a resumed run rendered only some).
struct Stage1Report {
  std::string markdown;
  std::map<std::string, int> paths;  // "ortho_layered" (reconstructed), "perspective" (the fallback)
};
Stage1Report stage1_report(const std::string& prompts_root, bool colmap);

}  // namespace dul
