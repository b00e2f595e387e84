// A 64-bit checksum of bytes, for catching flipped or swapped tensor bytes in checkpoints and
// bundles (not for security: anyone can forge it). Four independent lanes of multiply-rotate
// rounds over 8-byte words (the round of xxHash64; not its output, nothing outside dul reads it),
// so it runs at memory speed: bench/checksum_bench prints its rate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace dul {

uint64_t checksum64(const void* data, size_t size, uint64_t seed = 0);
// As 16 lower-case hex digits, the form files store.
std::string checksum_hex(uint64_t v);

}  // namespace dul
