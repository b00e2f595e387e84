// .npy: descriptors and labels.
#include <cstdint>

#include "core/error.h"
#include "core/formats/npy.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dul::fuzz::write_scratch("a.npy", data, size);
  try {
    const dul::NpyArray a = dul::read_npy(path);
    (void)a.numel();
  } catch (const dul::Error&) {
  }
  return 0;
}
