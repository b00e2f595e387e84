// torch::Tensor <-> safetensors files.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <torch/types.h>

#include "core/io/safetensors.h"

namespace dul {

using NamedTensors = std::vector<std::pair<std::string, torch::Tensor>>;

c10::ScalarType to_scalar_type(DType t);
// Throws Error for dtypes safetensors (our subset) cannot hold.
DType from_scalar_type(c10::ScalarType t);

// A CPU tensor holding a copy of the file's bytes (safe after the file is closed).
torch::Tensor read_tensor(const SafetensorsFile& file, const TensorInfo& info);
// Every tensor of a file, in header order.
NamedTensors load_safetensors(const std::string& path);
// Tensors are moved to CPU and made contiguous; written atomically.
void save_safetensors(const std::string& path, const NamedTensors& tensors,
                      const std::map<std::string, std::string>& metadata = {});

std::string shape_string(c10::IntArrayRef shape);  // "[2, 3]"

}  // namespace dul
