#include "apps/command.h"

#include <string>

namespace dul::apps {

const std::vector<Command>& command_table() {
  static const std::vector<Command> table = {
      {"demo", "run the whole method end to end on the embedded synthetic world", "", nullptr},
      {"train", "train a model from a YAML experiment config", "", nullptr},
      {"eval", "extract descriptors with a checkpoint and score a benchmark", "", nullptr},
      {"eval-descriptors", "score descriptor files with the benchmarks' official metrics", "", nullptr},
      {"descriptors", "write query and gallery descriptors to .npy files", "", nullptr},
      {"export", "write an inference bundle (weights, config, key layout) from a checkpoint", "", nullptr},
      {"render", "render the pseudo-satellite orthophoto (visual prompt) of one place", "", nullptr},
      {"render-dataset", "render the visual prompts of a whole benchmark", "", nullptr},
      {"priors", "compute edge, semantic and depth priors for UAV images", "", nullptr},
      {"synth", "generate the procedural cross-view world in a benchmark's layout", "", nullptr},
      {"data", "check a dataset tree: counts per split, view and altitude; bad files", "check", nullptr},
      {"sweep", "run and tabulate a set of experiment variants (ablations)", "", nullptr},
      {"select-t", "sweep the noise step t* on the validation split", "", nullptr},
      {"plugins", "list the registered plugins of every family", "*", nullptr},
      {"config", "print a fully resolved config, or a component's schema", "*", nullptr},
      {"weights", "inspect, compare and check safetensors weight files", "inspect diff", nullptr},
  };
  return table;
}

bool runs_in_lite(const Command& command, const std::string& sub) {
  const std::string lite = command.lite;
  if (lite == "*") return true;
  if (lite.empty() || sub.empty()) return false;
  return (" " + lite + " ").find(" " + sub + " ") != std::string::npos;
}

}  // namespace dul::apps
