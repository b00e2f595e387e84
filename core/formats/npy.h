// NumPy .npy files (format 1.0-3.0): read any little-endian numeric array as float32 or int64,
// write 2-D float32 arrays and 1-D int64 arrays (descriptors and labels).
#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

namespace dul {

struct NpyArray {
  std::vector<int64_t> shape;
  std::string dtype;         // as in the header, e.g. "<f4"
  std::vector<float> f32;    // for float and small integer dtypes
  std::vector<int64_t> i64;  // for integer dtypes (exact)
  bool is_integer = false;
  int64_t numel() const;
};

// The parsed header of a .npy file, checked against the file's size before anything is allocated.
struct NpyHeader {
  std::string descr;           // e.g. "<f4"
  char kind = 0;               // 'f', 'i', 'u' or 'b'
  int item_size = 0;           // bytes per element
  std::vector<int64_t> shape;  // every dimension >= 0
  uint64_t data_offset = 0;    // where the data starts
  uint64_t data_bytes = 0;     // numel * item_size, overflow-checked
};

// Reads and checks the header of `in` (a stream over the file `path`, whose size it reads), leaving
// `in` at the first data byte. Throws FormatError naming the file for a bad magic, header length,
// descr, shape token, Fortran order, a size that overflows, or data the file does not hold.
NpyHeader read_npy_header(std::istream& in, const std::string& path);

// Throws FormatError naming the file for a bad magic, header, dtype, Fortran order or size.
NpyArray read_npy(const std::string& path);

// Atomic writes.
void write_npy_f32(const std::string& path, const float* data, const std::vector<int64_t>& shape);
void write_npy_i64(const std::string& path, const int64_t* data, const std::vector<int64_t>& shape);

}  // namespace dul
