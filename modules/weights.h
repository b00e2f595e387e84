// Module weights in and out of safetensors files: the state dict in PyTorch's order (a module's
// own parameters, its own buffers, then its children), loading by name with a report of missing,
// unexpected and mis-shaped keys, aliases for legacy names, and the squeeze of 1x1 conv weights
// stored for a linear layer (original LDM checkpoints).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <torch/types.h>

#include "core/io/tensor_io.h"

namespace dul {

NamedTensors state_dict(const torch::nn::Module& m, bool with_buffers = true);

struct LoadOptions {
  bool strict = true;  // missing or mis-shaped keys are errors (unexpected ones are reported)
  std::string prefix;  // only the file's keys under this prefix, with it removed ("" : auto)
  std::vector<std::pair<std::string, std::string>> renames;  // substring replacements for legacy names
  bool skip_missing_lora = true;                             // LoRA adapters are not part of base checkpoints
};

struct LoadReport {
  std::vector<std::string> missing, unexpected, mismatched;
  int64_t loaded = 0;
  std::string prefix_used;
  bool ok() const { return missing.empty() && mismatched.empty(); }
  std::string summary(size_t max_items = 8) const;
};

// Compares a file with a module without changing it.
LoadReport check_weights(const torch::nn::Module& m, const std::string& path, const LoadOptions& o = {});
// Loads a file into a module; strict failures throw FormatError naming the file and the keys.
LoadReport load_weights(torch::nn::Module& m, const std::string& path, const LoadOptions& o = {});
// Writes the state dict (or the subset whose names satisfy `keep`).
void save_weights(const torch::nn::Module& m, const std::string& path, bool with_buffers = true,
                  const std::map<std::string, std::string>& metadata = {});

}  // namespace dul
