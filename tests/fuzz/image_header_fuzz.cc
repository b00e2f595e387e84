// The image header reader (core/io/image_header.h), which sees every image's first bytes before
// any decoder does, and the pixel budget check on what it returns.
#include <cstdint>

#include "core/error.h"
#include "core/io/image_header.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const dul::ImageHeader h = dul::read_image_header(data, size);
  try {
    dul::check_image_budget("fuzz", h);
  } catch (const dul::Error&) {
  }
  return 0;
}
