// COLMAP text models: cameras.txt, images.txt and points3D.txt, separated by "\n===\n".
#include <cstdint>

#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string dir =
      dul::fuzz::write_model_files(data, size, "text", {"cameras.txt", "images.txt", "points3D.txt"});
  try {
    (void)dul::colmap::read_text_model(dir);
  } catch (const dul::Error&) {
  }
  return 0;
}
