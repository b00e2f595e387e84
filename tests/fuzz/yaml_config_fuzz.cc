// YAML configs: parsing, then resolution (_base_ chains, merging, _delete_) from a file.
#include <cstdint>

#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/error.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dul::fuzz::write_scratch("c.yaml", data, size);
  try {
    dul::ConfigNode n = dul::load_config(path);
    (void)dul::emit_yaml(n);
    dul::apply_overrides(n, {"run.seed=3"});
  } catch (const dul::Error&) {
  }
  return 0;
}
