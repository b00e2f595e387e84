// The safetensors format, read memory-mapped (core/io/mapped_file.h) and strictly validated, written
// atomically.
//
// Layout: an 8-byte little-endian header length N, N bytes of JSON
//   {"name": {"dtype": "F32", "shape": [2, 3], "data_offsets": [begin, end]}, ...,
//    "__metadata__": {"key": "value"}}
// then the byte buffer; offsets are relative to the buffer's start. Every tensor's range must
// match shape x dtype, and the ranges must tile the buffer exactly (no gap, no overlap, no
// trailing bytes), as the reference implementation requires. Data is little-endian.
//
// Nothing here depends on LibTorch; core/io/tensor_io.h converts to and from torch::Tensor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/io/mapped_file.h"

namespace dul {

enum class DType { F64, F32, F16, BF16, I64, I32, I16, I8, U8, BOOL };

const char* dtype_name(DType t);
size_t dtype_size(DType t);
// Returns false for names outside the supported list.
bool parse_dtype(const std::string& name, DType& out);

struct TensorInfo {
  std::string name;
  DType dtype = DType::F32;
  std::vector<int64_t> shape;
  uint64_t begin = 0;  // byte offsets within the buffer
  uint64_t end = 0;

  int64_t numel() const;
  uint64_t nbytes() const { return end - begin; }
};

// Header sizes above this are refused: the reference implementation's bound.
constexpr uint64_t kMaxSafetensorsHeader = 100ull * 1024 * 1024;

class SafetensorsFile {
 public:
  // Maps and validates `path`; throws FormatError naming the file (and the tensor) on any defect.
  // The data is mapped, not read: a tensor's pages come in when it is first used.
  static SafetensorsFile open(const std::string& path);
  // Validates an in-memory image (the bytes must outlive the object).
  static SafetensorsFile from_bytes(const uint8_t* data, size_t size, const std::string& name);

  SafetensorsFile(SafetensorsFile&&) noexcept = default;
  SafetensorsFile& operator=(SafetensorsFile&&) noexcept = default;

  const std::string& path() const { return path_; }
  // In header order.
  const std::vector<TensorInfo>& tensors() const { return tensors_; }
  const TensorInfo* find(const std::string& name) const;
  // Throws FormatError naming the file when absent.
  const TensorInfo& at(const std::string& name) const;
  const uint8_t* data(const TensorInfo& t) const { return buffer_ + t.begin; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  int64_t total_numel() const;
  // The mapping behind data() (null for from_bytes): tensors that view it keep it alive.
  const std::shared_ptr<const MappedFile>& mapping() const { return map_; }

 private:
  SafetensorsFile() = default;
  void parse(const uint8_t* bytes, size_t size);

  std::string path_;
  std::shared_ptr<const MappedFile> map_;  // null for from_bytes
  const uint8_t* buffer_ = nullptr;
  std::vector<TensorInfo> tensors_;
  std::map<std::string, size_t> index_;
  std::map<std::string, std::string> metadata_;
};

struct TensorWrite {
  std::string name;
  DType dtype = DType::F32;
  std::vector<int64_t> shape;
  const void* data = nullptr;  // nbytes = numel x dtype_size, little-endian
};

// Writes atomically: a temporary file in the same folder, fsync, rename (and fsync of the
// folder), so readers see the old file or the new one, never a partial one.
void write_safetensors(const std::string& path, const std::vector<TensorWrite>& tensors,
                       const std::map<std::string, std::string>& metadata = {});

}  // namespace dul
