// An image's declared size, read from its header before anything is decoded, and the pixel
// budget it must fit. A 3 KB JPEG may declare 30000 x 30000: decoding it first would cost 2.7 GB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace dul {

struct ImageHeader {
  std::string format;  // "jpeg", "png", "bmp", "webp", "tiff"; empty when not recognised
  int64_t width = 0, height = 0;
};

// From the first bytes of the file (JPEG up to its frame header). An unrecognised format, or a
// recognised one whose header is cut short, gives format "" / size 0; the decoder decides then.
ImageHeader read_image_header(const uint8_t* data, size_t size);

// The most pixels (width x height) an image may declare: DUL_MAX_IMAGE_PIXELS, default 4096 x
// 4096 = 16.8 MP, 64 times the benchmarks' 512 x 512 frames (a 12 MP drone photo fits; a larger
// one needs the variable). A bad value is a ConfigError naming the variable.
int64_t max_image_pixels();

// Throws FormatError naming the file, its declared size and the budget when it is over it.
void check_image_budget(const std::string& path, const ImageHeader& h);

}  // namespace dul
