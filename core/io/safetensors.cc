// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/io/safetensors.h"

#include <algorithm>
#include <cstring>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dul {
namespace {

struct DTypeRow {
  DType type;
  const char* name;
  size_t size;
};
constexpr DTypeRow kDTypes[] = {
    {DType::F64, "F64", 8}, {DType::F32, "F32", 4},   {DType::F16, "F16", 2}, {DType::BF16, "BF16", 2},
    {DType::I64, "I64", 8}, {DType::I32, "I32", 4},   {DType::I16, "I16", 2}, {DType::I8, "I8", 1},
    {DType::U8, "U8", 1},   {DType::BOOL, "BOOL", 1},
};

std::string supported_dtypes() {
  std::string s;
  for (const auto& r : kDTypes) s += (s.empty() ? "" : ", ") + std::string(r.name);
  return s;
}

std::string shape_str(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

using Json = nlohmann::ordered_json;

}  // namespace

const char* dtype_name(DType t) {
  for (const auto& r : kDTypes)
    if (r.type == t) return r.name;
  return "?";
}

size_t dtype_size(DType t) {
  for (const auto& r : kDTypes)
    if (r.type == t) return r.size;
  return 0;
}

bool parse_dtype(const std::string& name, DType& out) {
  for (const auto& r : kDTypes) {
    if (name == r.name) {
      out = r.type;
      return true;
    }
  }
  return false;
}

int64_t TensorInfo::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

SafetensorsFile SafetensorsFile::open(const std::string& path) {
  SafetensorsFile f;
  f.path_ = path;
  f.map_ = MappedFile::open(path);
  if (f.map_->size() < 8)
    throw FormatError(path + ": file is " + std::to_string(f.map_->size()) +
                      " bytes, too short for the 8-byte header length of a safetensors file");
  f.parse(f.map_->data(), f.map_->size());
  return f;
}

SafetensorsFile SafetensorsFile::from_bytes(const uint8_t* data, size_t size, const std::string& name) {
  SafetensorsFile f;
  f.path_ = name;
  if (size < 8)
    throw FormatError(name + ": file is " + std::to_string(size) +
                      " bytes, too short for the 8-byte header length of a safetensors file");
  f.parse(data, size);
  return f;
}

void SafetensorsFile::parse(const uint8_t* bytes, size_t size) {
  const std::string& P = path_;
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[i];  // little-endian
  if (n > kMaxSafetensorsHeader)
    throw FormatError(P + ": header length " + std::to_string(n) + " exceeds the limit of " +
                      std::to_string(kMaxSafetensorsHeader) + " bytes (not a safetensors file?)");
  if (n > size - 8)
    throw FormatError(P + ": header length " + std::to_string(n) + " runs past the end of the file (" +
                      std::to_string(size) + " bytes; truncated?)");
  if (n == 0 || bytes[8] != '{') throw FormatError(P + ": header does not start with '{' (not a safetensors file?)");

  const char* hb = reinterpret_cast<const char*>(bytes + 8);
  Json header;
  try {
    // Track keys per object to reject duplicates, which JSON parsers otherwise merge silently.
    std::vector<std::set<std::string>> keys;
    auto cb = [&](int /*depth*/, Json::parse_event_t ev, Json& parsed) {
      if (ev == Json::parse_event_t::object_start) {
        keys.emplace_back();
      } else if (ev == Json::parse_event_t::object_end) {
        keys.pop_back();
      } else if (ev == Json::parse_event_t::key) {
        const std::string k = parsed.get<std::string>();
        if (!keys.back().insert(k).second)
          throw FormatError(P + ": duplicate " + (keys.size() == 1 ? "tensor name '" : "field '") + k +
                            "' in the header");
      }
      return true;
    };
    header = Json::parse(hb, hb + n, cb);
  } catch (const Json::exception& e) {
    throw FormatError(P + ": header is not valid JSON: " + e.what());
  }
  if (!header.is_object()) throw FormatError(P + ": header is not a JSON object");

  const uint64_t buffer_size = size - 8 - n;
  buffer_ = bytes + 8 + n;

  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const Json& v = it.value();
    if (name == "__metadata__") {
      if (!v.is_object()) throw FormatError(P + ": __metadata__ must be an object of strings");
      for (auto m = v.begin(); m != v.end(); ++m) {
        if (!m.value().is_string()) throw FormatError(P + ": __metadata__ value of '" + m.key() + "' is not a string");
        metadata_[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string T = P + ": tensor '" + name + "'";
    if (!v.is_object()) throw FormatError(T + ": header entry is not an object");
    for (auto f = v.begin(); f != v.end(); ++f)
      if (f.key() != "dtype" && f.key() != "shape" && f.key() != "data_offsets")
        throw FormatError(T + ": unknown field '" + f.key() + "'");
    for (const char* field : {"dtype", "shape", "data_offsets"})
      if (!v.contains(field)) throw FormatError(T + ": missing '" + field + "'");

    TensorInfo info;
    info.name = name;
    if (!v["dtype"].is_string()) throw FormatError(T + ": dtype is not a string");
    const std::string dt = v["dtype"].get<std::string>();
    if (!parse_dtype(dt, info.dtype))
      throw FormatError(T + ": unsupported dtype '" + dt + "' (supported: " + supported_dtypes() + ")");

    const Json& shape = v["shape"];
    if (!shape.is_array()) throw FormatError(T + ": shape is not a list");
    uint64_t elems = 1;
    bool overflow = false;
    for (const Json& d : shape) {
      if (!d.is_number_unsigned() || d.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX))
        throw FormatError(T + ": shape must hold non-negative integers, found " + d.dump());
      const uint64_t dim = d.get<uint64_t>();
      info.shape.push_back(static_cast<int64_t>(dim));
      // Every partial product must fit in int64 (numel's type), even when a later 0 empties the tensor.
      overflow |= __builtin_mul_overflow(elems, dim, &elems) || elems > static_cast<uint64_t>(INT64_MAX);
    }
    uint64_t expected = 0;
    overflow |= __builtin_mul_overflow(elems, dtype_size(info.dtype), &expected);
    if (overflow) throw FormatError(T + ": shape " + shape_str(info.shape) + " is too large");

    const Json& off = v["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      throw FormatError(T + ": data_offsets must be [begin, end], two non-negative integers; found " + off.dump());
    info.begin = off[0].get<uint64_t>();
    info.end = off[1].get<uint64_t>();
    if (info.end < info.begin)
      throw FormatError(T + ": data_offsets [" + std::to_string(info.begin) + ", " + std::to_string(info.end) +
                        "] end before they begin");
    if (info.end > buffer_size)
      throw FormatError(T + ": data_offsets [" + std::to_string(info.begin) + ", " + std::to_string(info.end) +
                        "] lie outside the data buffer of " + std::to_string(buffer_size) + " bytes (truncated file?)");
    if (info.end - info.begin != expected)
      throw FormatError(T + ": shape " + shape_str(info.shape) + " x " + dt + " needs " + std::to_string(expected) +
                        " bytes but data_offsets span " + std::to_string(info.end - info.begin));
    index_[name] = tensors_.size();
    tensors_.push_back(std::move(info));
  }

  // The ranges must tile [0, buffer_size) exactly.
  std::vector<const TensorInfo*> order;
  for (const auto& t : tensors_) order.push_back(&t);
  std::stable_sort(order.begin(), order.end(), [](const TensorInfo* a, const TensorInfo* b) {
    return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
  });
  uint64_t cursor = 0;
  const TensorInfo* prev = nullptr;
  for (const TensorInfo* t : order) {
    if (t->begin < cursor)
      throw FormatError(P + ": tensor '" + t->name + "' overlaps tensor '" + prev->name + "' (bytes " +
                        std::to_string(t->begin) + ".." + std::to_string(cursor) + ")");
    if (t->begin > cursor)
      throw FormatError(P + ": " + std::to_string(t->begin - cursor) + " bytes before tensor '" + t->name +
                        "' belong to no tensor (data_offsets are not contiguous)");
    cursor = t->end;
    prev = t;
  }
  if (cursor != buffer_size)
    throw FormatError(P + ": " + std::to_string(buffer_size - cursor) +
                      " bytes after the last tensor belong to no tensor");
}

const TensorInfo* SafetensorsFile::find(const std::string& name) const {
  auto it = index_.find(name);
  return it == index_.end() ? nullptr : &tensors_[it->second];
}

const TensorInfo& SafetensorsFile::at(const std::string& name) const {
  const TensorInfo* t = find(name);
  if (!t) throw FormatError(path_ + ": no tensor named '" + name + "'");
  return *t;
}

int64_t SafetensorsFile::total_numel() const {
  int64_t n = 0;
  for (const auto& t : tensors_) n += t.numel();
  return n;
}

void write_safetensors(const std::string& path, const std::vector<TensorWrite>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  Json header = Json::object();
  if (!metadata.empty()) {
    Json m = Json::object();
    for (const auto& [k, v] : metadata) m[k] = v;
    header["__metadata__"] = m;
  }
  std::set<std::string> names;
  uint64_t offset = 0;
  for (const auto& t : tensors) {
    if (t.name == "__metadata__" || !names.insert(t.name).second)
      throw Error(path + ": cannot write tensor name '" + t.name + "' twice or as a reserved name");
    uint64_t bytes = dtype_size(t.dtype);
    for (int64_t d : t.shape) {
      if (d < 0) throw Error(path + ": tensor '" + t.name + "' has a negative dimension");
      bytes *= static_cast<uint64_t>(d);
    }
    Json e = Json::object();
    e["dtype"] = dtype_name(t.dtype);
    e["shape"] = t.shape;
    e["data_offsets"] = {offset, offset + bytes};
    header[t.name] = e;
    offset += bytes;
  }
  std::string h = header.dump();
  h.append((8 - (h.size() % 8)) % 8, ' ');  // keep the buffer 8-byte aligned, as the reference does
  uint8_t len[8];
  uint64_t n = h.size();
  for (int i = 0; i < 8; ++i) len[i] = static_cast<uint8_t>(n >> (8 * i));

  AtomicFile out(path);
  out.write(len, 8);
  out.write(h.data(), h.size());
  for (const auto& t : tensors) {
    size_t bytes = dtype_size(t.dtype);
    for (int64_t d : t.shape) bytes *= static_cast<size_t>(d);
    if (bytes) out.write(t.data, bytes);
  }
  out.commit();
}

}  // namespace dul
