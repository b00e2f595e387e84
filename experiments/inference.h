// A model ready for descriptors: built from an experiment config, with a training checkpoint's
// tensors (or an exported bundle's) loaded, in eval mode on the configured device.
#pragma once

#include <string>

#include "experiments/experiment_config.h"
#include "modules/model.h"

namespace dul {

// The model of a config on `device`, its random initialisation seeded from run.seed: the frozen
// parts without weight files come out the same in the trainer and here, so a checkpoint of the
// trainable tensors is enough to rebuild the trained model.
DiffusionUavLoc build_model(const ExperimentConfig& cfg, c10::Device device);

// A checkpoint folder from what a user names: a model.safetensors file, a checkpoint folder, a
// run folder (its newest complete checkpoint), or a folder of runs (runs/<name>: its newest run).
std::string resolve_checkpoint(const std::string& path);

// The config of a checkpoint's run (<run>/config.yaml beside <run>/checkpoints/<name>/).
std::string config_of_checkpoint(const std::string& checkpoint);

DiffusionUavLoc load_trained_model(const ExperimentConfig& cfg, const std::string& checkpoint);

}  // namespace dul
