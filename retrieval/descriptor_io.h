// Descriptor and label files of `dul eval-descriptors`:
//   descriptors  .npy, 2-D [N, D], float32 (float64 accepted, converted), C order
//   labels       .npy of any integer dtype, 1-D [N] or [N, 1]; or text, one integer per line
//                (blank lines and lines starting with '#' are skipped)
// Every error names the file (and the row or line at fault).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/types.h>

namespace dul {

// Maps the file and views its data without a copy (float32 whose data is 4-byte aligned, as
// numpy writes it; float64 is converted), then checks for NaN and infinite values.
torch::Tensor load_descriptors(const std::string& path);
// Beside a descriptor set while `dul descriptors` swaps a new one in; a set with it is refused.
inline constexpr const char* kDescriptorSwapMarker = ".descriptors-incomplete";

std::vector<int64_t> load_labels(const std::string& path);

}  // namespace dul
