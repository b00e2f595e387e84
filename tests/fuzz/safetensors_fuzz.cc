// safetensors: the header (JSON, dtypes, shapes, offsets) from a file, as dul reads weights.
#include <cstdint>

#include "core/error.h"
#include "core/io/safetensors.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dul::fuzz::write_scratch("w.safetensors", data, size);
  try {
    const dul::SafetensorsFile f = dul::SafetensorsFile::open(path);
    uint64_t sum = 0;
    for (const auto& t : f.tensors()) {
      const uint8_t* p = f.data(t);
      for (uint64_t k = 0; k < t.nbytes(); k += 4096) sum += p[k];  // every page of every tensor
      sum += static_cast<uint64_t>(t.numel());
    }
    (void)sum;
  } catch (const dul::Error&) {
  }
  return 0;
}
