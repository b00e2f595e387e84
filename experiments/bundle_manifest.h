// bundle.json, the description of an inference bundle (experiments/bundle.h), parsed and checked
// on its own: torch-free, so the fuzz targets reach it. Every defect is a FormatError naming the
// file and the key.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace dul {

// The layout `dul export` writes and this dul reads.
inline constexpr const char* kBundleFormat = "dul-bundle-1";

struct BundleManifest {
  std::string lora;          // none, merged or separate
  int64_t t_star = 0;        // non-negative
  std::string readout;       // as written (the loader compares it with config.yaml's)
  nlohmann::json checksums;  // file -> {tensor -> checksum}; null for a bundle from before they were recorded
};

BundleManifest parse_bundle_manifest(const std::string& text, const std::string& path);

}  // namespace dul
