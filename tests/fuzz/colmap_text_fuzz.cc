// COLMAP text models: cameras.txt, images.txt and points3D.txt, separated by "\n===\n".
#include <cstdint>
#include <filesystem>

#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto parts = dul::fuzz::split_parts(data, size, 3);
  const std::string dir = dul::fuzz::scratch_dir() + "/text";
  std::filesystem::create_directories(dir);
  const char* names[] = {"text/cameras.txt", "text/images.txt", "text/points3D.txt"};
  for (size_t k = 0; k < 3; ++k) {
    const std::string& p = k < parts.size() ? parts[k] : std::string();
    dul::fuzz::write_scratch(names[k], reinterpret_cast<const uint8_t*>(p.data()), p.size());
  }
  try {
    (void)dul::colmap::read_text_model(dir);
  } catch (const dul::Error&) {
  }
  return 0;
}
