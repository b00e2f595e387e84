// COLMAP binary models: cameras.bin, images.bin and points3D.bin, separated by "\n===\n".
#include <cstdint>

#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string dir =
      dul::fuzz::write_model_files(data, size, "bin", {"cameras.bin", "images.bin", "points3D.bin"});
  try {
    (void)dul::colmap::read_binary_model(dir);
  } catch (const dul::Error&) {
  }
  return 0;
}
