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

#include "core/io/tensor_io.h"

namespace dul {

struct CheckpointContents {
  NamedTensors model;
  NamedTensors optimizer;  // optimizer state and any other tensors of the trainer (RNG states, ...)
  nlohmann::json state;
};

// Writes <checkpoints_dir>/<name> atomically; returns its path. state.json also records every
// tensor's checksum per file (`files`), computed from the bytes written.
std::string write_checkpoint(const std::string& checkpoints_dir, const std::string& name, const CheckpointContents& c);
// Reads and verifies: state.json parses and its train.step (and the other counters) are
// non-negative integers; each file holds exactly the recorded tensors with their checksums; no
// model weight is NaN or Inf. Any defect is a FormatError naming the file and the key or tensor.
CheckpointContents read_checkpoint(const std::string& dir);
// state.json alone, parsed and checked as above.
nlohmann::json read_checkpoint_state(const std::string& dir);
// train.step of a parsed state.json, checked as above (`file` names it in errors).
int64_t checkpoint_step(const nlohmann::json& state, const std::string& file);
// One tensor file of a checkpoint against the checksums its state.json recorded (a checkpoint
// from before they were recorded is loaded with a warning).
void verify_checkpoint_file(const std::string& dir, const std::string& file, const nlohmann::json& state);
// Complete checkpoints (with a valid state.json, not temporary), oldest first by step; one that
// is skipped is logged as a warning naming why.
std::vector<std::string> list_checkpoints(const std::string& checkpoints_dir);
// Deletes all but the newest `keep_last` and those named in `keep`.
void prune_checkpoints(const std::string& checkpoints_dir, int keep_last, const std::vector<std::string>& keep);

}  // namespace dul
