// bundle.json's reader (experiments/bundle_manifest.h): any bytes give a manifest or a dul error.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "experiments/bundle_manifest.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    (void)dul::parse_bundle_manifest(std::string(reinterpret_cast<const char*>(data), size), "bundle.json");
  } catch (const dul::Error&) {
  }
  return 0;
}
