// Training checkpoints: a folder per checkpoint,
//
//   <run>/checkpoints/step-00000100/model.safetensors      the trainable tensors (or all, on request)
//                                  /optimizer.safetensors  optimizer state, grad scaler, RNG states
//                                  /state.json             step, epoch, position in the data order, ...
//
// written under a temporary name and renamed into place once complete, so a checkpoint is either
// whole or absent (a run killed at any moment leaves the previous one loadable).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/optim/optimizer.h>

#include "core/tensor_io.h"

namespace dul {

struct CheckpointContents {
  NamedTensors model;
  NamedTensors optimizer;  // optimizer state and any other tensors of the trainer (RNG states, ...)
  nlohmann::json state;
};

// Writes <checkpoints_dir>/<name> atomically; returns its path.
std::string write_checkpoint(const std::string& checkpoints_dir, const std::string& name, const CheckpointContents& c);
CheckpointContents read_checkpoint(const std::string& dir);
// Complete checkpoints (with state.json, not temporary), oldest first by step.
std::vector<std::string> list_checkpoints(const std::string& checkpoints_dir);
// Deletes all but the newest `keep_last` and those named in `keep`.
void prune_checkpoints(const std::string& checkpoints_dir, int keep_last, const std::vector<std::string>& keep);

// Adam, AdamW and SGD state as named tensors ("group0.param3.exp_avg", ...), and back.
NamedTensors optimizer_state(torch::optim::Optimizer& opt);
// The state's tensors become the optimizer's own (not copied): from a checkpoint file that is
// free; from a live optimizer, pass copies.
void load_optimizer_state(torch::optim::Optimizer& opt, const NamedTensors& state, const std::string& source);

}  // namespace dul
