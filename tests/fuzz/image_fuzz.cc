// The image readers' entry points: the marker check (dul data check, the pre-training check)
// and the decoder (every sample), as PNG and as JPEG by name (the check goes by the bytes).
#include <cstdint>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/image_io.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (const char* name : {"i.png", "i.jpg"}) {
    const std::string path = dul::fuzz::write_scratch(name, data, size);
    try {
      dul::check_image_file(path);
    } catch (const dul::Error&) {
    }
    try {
      (void)dul::read_image(path, cv::IMREAD_UNCHANGED);
    } catch (const dul::Error&) {
    }
  }
  return 0;
}
