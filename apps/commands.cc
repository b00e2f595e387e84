#include <CLI/CLI.hpp>

#include "apps/command.h"

namespace dul::apps {

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
      {"demo", "run the whole method end to end on the embedded synthetic world", setup_demo},
      {"train", "train a model from a YAML experiment config", setup_train},
      {"eval", "extract descriptors with a checkpoint and score a benchmark", setup_eval},
      {"eval-descriptors", "score descriptor files with the benchmarks' official metrics", setup_eval_descriptors},
      {"descriptors", "write query and gallery descriptors to .npy files", setup_descriptors},
      {"export", "write an inference bundle (weights, config, key layout) from a checkpoint", setup_export},
      {"render", "render the pseudo-satellite orthophoto (visual prompt) of one place", setup_render},
      {"render-dataset", "render the visual prompts of a whole benchmark", setup_render_dataset},
      {"priors", "compute edge, semantic and depth priors for UAV images", setup_priors},
      {"synth", "generate the procedural cross-view world in a benchmark's layout", setup_synth},
      {"data", "check a dataset tree: counts per split, view and altitude; bad files", setup_data},
      {"sweep", "run and tabulate a set of experiment variants (ablations)", setup_sweep},
      {"select-t", "sweep the noise step t* on the validation split", setup_select_t},
      {"plugins", "list the registered plugins of every family", setup_plugins},
      {"config", "print a fully resolved config, or a component's schema", setup_config},
      {"weights", "inspect, compare and check safetensors weight files", setup_weights},
  };
  return table;
}

}  // namespace dul::apps
