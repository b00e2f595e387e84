// Reads of files a user names (configs, label lists, sidecars, images), bounded before a byte
// is read: the path must be a regular file (a directory, FIFO, device or socket is refused by
// name, and a FIFO never blocks the open) no larger than the caller's limit. The type is taken
// from the opened descriptor, so a file swapped after the check cannot slip through.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dul {

// Byte limits of the readers that use this, each far above what a real file of its kind holds.
inline constexpr uint64_t kMaxConfigBytes = 1ull << 20;       // a YAML config or `_base_`
inline constexpr uint64_t kMaxSidecarBytes = 16ull << 20;     // state.json, bundle.json, sidecars
inline constexpr uint64_t kMaxLabelFileBytes = 256ull << 20;  // a label list (text or .npy)
inline constexpr uint64_t kMaxImageFileBytes = 512ull << 20;  // one encoded image

// Throws FormatError "<path>: <what> is a directory, not a file" (or a FIFO, a device, ...), or
// "<path>: <what> is N bytes, over the limit of M" when it is larger than `max_bytes`.
std::string read_bounded_text(const std::string& path, uint64_t max_bytes, const std::string& what);
std::vector<uint8_t> read_bounded_bytes(const std::string& path, uint64_t max_bytes, const std::string& what);
// The same checks without reading; returns the size in bytes.
uint64_t check_regular_file(const std::string& path, uint64_t max_bytes, const std::string& what);

}  // namespace dul
