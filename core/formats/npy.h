// NumPy .npy files (format 1.0-3.0): read any little-endian numeric array as float32 or int64,
// write 2-D float32 arrays and 1-D int64 arrays (descriptors and labels).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dul {

struct NpyArray {
  std::vector<int64_t> shape;
  std::string dtype;          // as in the header, e.g. "<f4"
  std::vector<float> f32;     // for float and small integer dtypes
  std::vector<int64_t> i64;   // for integer dtypes (exact)
  bool is_integer = false;
  int64_t numel() const;
};

// Throws FormatError naming the file for a bad magic, header, dtype, Fortran order or size.
NpyArray read_npy(const std::string& path);

// Atomic writes.
void write_npy_f32(const std::string& path, const float* data, const std::vector<int64_t>& shape);
void write_npy_i64(const std::string& path, const int64_t* data, const std::vector<int64_t>& shape);

}  // namespace dul
