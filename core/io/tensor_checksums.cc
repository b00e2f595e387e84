#include "core/io/tensor_checksums.h"

#include "core/error.h"
#include "core/io/checksum.h"

namespace dul {

nlohmann::json safetensors_checksums(const SafetensorsFile& f) {
  nlohmann::json out = nlohmann::json::object();
  for (const TensorInfo& t : f.tensors()) {
    std::string desc = t.name + "|" + dtype_name(t.dtype);
    for (int64_t d : t.shape) desc += "," + std::to_string(d);
    const uint64_t seed = checksum64(desc.data(), desc.size());
    out[t.name] = checksum_hex(checksum64(f.data(t), static_cast<size_t>(t.nbytes()), seed));
  }
  return out;
}

void verify_safetensors_checksums(const std::string& path, const nlohmann::json& want) {
  const nlohmann::json have = safetensors_checksums(SafetensorsFile::open(path));
  for (const auto& [name, sum] : want.items()) {
    const auto h = have.find(name);
    if (h == have.end())
      throw FormatError(path + ": tensor '" + name + "' is missing (it was recorded when the file was written)");
    if (*h != sum)
      throw FormatError(path + ": tensor '" + name +
                        "' does not match its recorded checksum (its bytes changed after it was written)");
  }
  for (const auto& [name, sum] : have.items())
    if (!want.contains(name)) throw FormatError(path + ": tensor '" + name + "' was not in the file as written");
}

}  // namespace dul
