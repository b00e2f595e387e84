#include <CLI/CLI.hpp>

#include "apps/command.h"

namespace dul::apps {

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
      {"demo", "run the whole method end to end on the embedded synthetic world", setup_demo},
      {"train", "train a model from a YAML experiment config", setup_train},
      {"eval", "extract descriptors with a checkpoint and score a benchmark", setup_not_implemented},
      {"eval-descriptors", "score descriptor files with the benchmarks' official metrics", setup_eval_descriptors},
      {"descriptors", "write query and gallery descriptors to .npy files", setup_not_implemented},
      {"export", "write an inference bundle (weights, config, key layout) from a checkpoint", setup_not_implemented},
      {"render", "render the pseudo-satellite orthophoto (visual prompt) of one place", setup_render},
      {"render-dataset", "render the visual prompts of a whole benchmark", setup_render_dataset},
      {"priors", "compute edge, semantic and depth priors for UAV images", setup_priors},
      {"synth", "generate the procedural cross-view world in a benchmark's layout", setup_synth},
      {"data", "check a dataset tree: counts per split, view and altitude; bad files", setup_data},
      {"sweep", "run and tabulate a set of experiment variants (ablations)", setup_not_implemented},
      {"select-t", "sweep the noise step t* on the validation split", setup_not_implemented},
      {"plugins", "list the registered plugins of every family", setup_plugins},
      {"config", "print a fully resolved config, or a component's schema", setup_config},
      {"weights", "inspect, compare and check safetensors weight files", setup_weights},
  };
  return table;
}

Runner setup_not_implemented(CLI::App& sub) {
  sub.allow_extras();
  std::string name = sub.get_name();
  return [name] {
    std::fprintf(stderr, "dul %s: not implemented yet\n", name.c_str());
    return 2;
  };
}

}  // namespace dul::apps
