// The checksums that checkpoints (state.json `files`) and bundles (bundle.json `checksums`)
// record for their safetensors files, and their verification on load: a tensor missing, added,
// swapped or with one flipped byte is an error naming the file and the tensor.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/io/safetensors.h"

namespace dul {

// name -> 16 hex digits over the tensor's name, dtype, shape and bytes as the file stores them.
nlohmann::json safetensors_checksums(const SafetensorsFile& f);
// Throws FormatError "<path>: tensor 'x' ..." unless the file holds exactly `want`'s tensors
// with their checksums. `want` must be an object (a caller checks the key it came from).
void verify_safetensors_checksums(const std::string& path, const nlohmann::json& want);

}  // namespace dul
