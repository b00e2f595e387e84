// Where eval, descriptors and select-t get their model: a training checkpoint (with the run's
// config, or a config given first) or an exported bundle; positional `key=value` overrides apply
// to that config (e.g. data.root=/data/University-1652 for a bundle).
#pragma once

#include <string>
#include <vector>

#include "datasets/cross_view_dataset.h"
#include "experiments/experiment_config.h"
#include "modules/model.h"

namespace CLI {
class App;
}

namespace dul::apps {

struct ModelSourceArgs {
  std::vector<std::string> positional;  // [CFG.yaml] [key=value ...]
  std::string checkpoint, bundle;
};

void add_model_source(CLI::App& sub, ModelSourceArgs& a);

struct LoadedModel {
  ResolvedConfig config;
  DiffusionUavLoc model{nullptr};
  std::string checkpoint;  // resolved checkpoint folder ("" for a bundle)
};

LoadedModel load_model_source(const ModelSourceArgs& a);

// The config's dataset, and its sets of a split: eval (the benchmark's) or val (held-out places).
std::shared_ptr<CrossViewDataset> dataset_of(const ExperimentConfig& cfg);
const std::vector<EvalSet>& sets_of_split(CrossViewDataset& data, const std::string& split);

// <run>/<what>/<checkpoint name>, or <bundle>/<what>: where outputs go by default.
std::string default_output_dir(const ModelSourceArgs& src, const LoadedModel& m, const std::string& what);

}  // namespace dul::apps
