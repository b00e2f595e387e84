#include "experiments/bundle_manifest.h"

#include "core/error.h"

namespace dul {

BundleManifest parse_bundle_manifest(const std::string& text, const std::string& path) {
  nlohmann::json b;
  try {
    b = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(path + ": bad JSON: " + e.what());
  }
  if (!b.is_object()) throw FormatError(path + ": not a JSON object");
  auto key = [&](const char* k) -> const nlohmann::json& {
    if (!b.contains(k)) throw FormatError(path + ": key '" + k + "' is missing");
    return b.at(k);
  };
  if (key("format") != kBundleFormat)
    throw FormatError(path + ": key 'format' is " + key("format").dump() + "; this dul reads \"" + kBundleFormat +
                      "\"");
  BundleManifest m;
  const nlohmann::json& lora = key("lora");
  if (!lora.is_string() || (lora != "none" && lora != "merged" && lora != "separate"))
    throw FormatError(path + ": key 'lora' is " + lora.dump() + ", not none, merged or separate");
  m.lora = lora.get<std::string>();
  const nlohmann::json& t = key("t_star");
  if (!t.is_number_integer() || t.get<int64_t>() < 0)
    throw FormatError(path + ": key 't_star' is " + t.dump() + ", not a non-negative integer");
  m.t_star = t.get<int64_t>();
  const nlohmann::json& r = key("readout");
  if (!r.is_string()) throw FormatError(path + ": key 'readout' is " + r.dump() + ", not a string");
  m.readout = r.get<std::string>();
  if (b.contains("checksums")) {
    m.checksums = b.at("checksums");
    if (!m.checksums.is_object()) throw FormatError(path + ": key 'checksums' is not an object");
    for (const char* f : {"model.safetensors", "lora.safetensors"}) {
      const bool needed = std::string(f) == "model.safetensors" || m.lora == "separate";
      if (needed && (!m.checksums.contains(f) || !m.checksums.at(f).is_object()))
        throw FormatError(path + ": key 'checksums." + f + "' is missing or not an object");
      if (!m.checksums.contains(f)) continue;
      for (const auto& [name, sum] : m.checksums.at(f).items())
        if (!sum.is_string() || sum.get<std::string>().size() != 16)
          throw FormatError(path + ": key 'checksums." + f + "." + name + "' is not a checksum of 16 hex digits");
    }
  }
  return m;
}

}  // namespace dul
