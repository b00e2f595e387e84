#include "core/io/tensor_io.h"

#include <cstdint>
#include <cstring>

#include "core/error.h"

namespace dul {

c10::ScalarType to_scalar_type(DType t) {
  switch (t) {
    case DType::F64:
      return torch::kFloat64;
    case DType::F32:
      return torch::kFloat32;
    case DType::F16:
      return torch::kFloat16;
    case DType::BF16:
      return torch::kBFloat16;
    case DType::I64:
      return torch::kInt64;
    case DType::I32:
      return torch::kInt32;
    case DType::I16:
      return torch::kInt16;
    case DType::I8:
      return torch::kInt8;
    case DType::U8:
      return torch::kUInt8;
    case DType::BOOL:
      return torch::kBool;
  }
  return torch::kFloat32;
}

DType from_scalar_type(c10::ScalarType t) {
  switch (t) {
    case torch::kFloat64:
      return DType::F64;
    case torch::kFloat32:
      return DType::F32;
    case torch::kFloat16:
      return DType::F16;
    case torch::kBFloat16:
      return DType::BF16;
    case torch::kInt64:
      return DType::I64;
    case torch::kInt32:
      return DType::I32;
    case torch::kInt16:
      return DType::I16;
    case torch::kInt8:
      return DType::I8;
    case torch::kUInt8:
      return DType::U8;
    case torch::kBool:
      return DType::BOOL;
    default:
      throw Error(std::string("safetensors cannot store tensors of type ") + c10::toString(t));
  }
}

torch::Tensor read_tensor(const SafetensorsFile& file, const TensorInfo& info) {
  const auto options = torch::TensorOptions().dtype(to_scalar_type(info.dtype));
  const uint8_t* bytes = file.data(info);
  // A view of the mapping (no copy, the pages already read by MAP_POPULATE) when the bytes are
  // aligned for the element type; the view keeps the mapping alive and may be written in place
  // (private pages). Otherwise, and for in-memory files, a copy.
  const auto& map = file.mapping();
  if (map && info.nbytes() && reinterpret_cast<uintptr_t>(bytes) % dtype_size(info.dtype) == 0) {
    uint8_t* p = map->mutable_data() + (bytes - map->data());
    return torch::from_blob(
        p, info.shape, [keep = map](void*) mutable { keep.reset(); }, options);
  }
  torch::Tensor t = torch::empty(info.shape, options);
  if (info.nbytes()) std::memcpy(t.data_ptr(), bytes, info.nbytes());
  return t;
}

NamedTensors load_safetensors(const std::string& path) {
  SafetensorsFile f = SafetensorsFile::open(path);
  NamedTensors out;
  out.reserve(f.tensors().size());
  for (const auto& info : f.tensors()) out.emplace_back(info.name, read_tensor(f, info));
  return out;
}

void save_safetensors(const std::string& path, const NamedTensors& tensors,
                      const std::map<std::string, std::string>& metadata) {
  std::vector<torch::Tensor> keep;  // owns the contiguous CPU copies while writing
  std::vector<TensorWrite> writes;
  keep.reserve(tensors.size());
  for (const auto& [name, t] : tensors) {
    if (!t.defined()) throw Error(path + ": tensor '" + name + "' is undefined");
    keep.push_back(t.detach().to(torch::kCPU).contiguous());
    const auto& c = keep.back();
    writes.push_back(TensorWrite{name, from_scalar_type(c.scalar_type()), c.sizes().vec(), c.data_ptr()});
  }
  write_safetensors(path, writes, metadata);
}

std::string shape_string(c10::IntArrayRef shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace dul
