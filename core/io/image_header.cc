// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/io/image_header.h"

#include <fmt/format.h>

#include "core/error.h"
#include "core/runtime/env_switch.h"

namespace dul {
namespace {

uint32_t be16(const uint8_t* p) { return (uint32_t{p[0]} << 8) | p[1]; }
uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}
uint32_t le16(const uint8_t* p) { return (uint32_t{p[1]} << 8) | p[0]; }
uint32_t le24(const uint8_t* p) { return (uint32_t{p[2]} << 16) | (uint32_t{p[1]} << 8) | p[0]; }
uint32_t le32(const uint8_t* p) {
  return (uint32_t{p[3]} << 24) | (uint32_t{p[2]} << 16) | (uint32_t{p[1]} << 8) | p[0];
}

ImageHeader jpeg(const uint8_t* d, size_t n) {
  // Walk the marker segments to the first start-of-frame (SOF0-SOF15 but DHT, JPG and DAC).
  size_t k = 2;
  while (k + 4 <= n) {
    if (d[k] != 0xFF) return {};
    const uint8_t m = d[k + 1];
    if (m == 0xFF) {  // fill byte
      ++k;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // markers without a length
      k += 2;
      continue;
    }
    const size_t len = be16(d + k + 2);
    if (len < 2) return {};
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (k + 9 > n) return {};
      return {"jpeg", be16(d + k + 7), be16(d + k + 5)};
    }
    if (m == 0xDA || m == 0xD9) return {};  // scan data before any frame header
    k += 2 + len;
  }
  return {};
}

ImageHeader tiff(const uint8_t* d, size_t n) {
  const bool le = d[0] == 'I';
  auto u16 = [&](size_t at) { return le ? le16(d + at) : be16(d + at); };
  auto u32 = [&](size_t at) { return le ? le32(d + at) : be32(d + at); };
  const size_t ifd = u32(4);
  if (ifd + 2 > n) return {};
  const size_t count = u16(ifd);
  ImageHeader h{"tiff", 0, 0};
  for (size_t e = 0; e < count; ++e) {
    const size_t at = ifd + 2 + 12 * e;
    if (at + 12 > n) break;
    const uint32_t tag = u16(at), type = u16(at + 2);
    const int64_t v = type == 3 ? u16(at + 8) : u32(at + 8);  // SHORT or LONG
    if (tag == 256) h.width = v;
    if (tag == 257) h.height = v;
  }
  return h.width > 0 && h.height > 0 ? h : ImageHeader{};
}

ImageHeader webp(const uint8_t* d, size_t n) {
  if (n < 30) return {};
  const std::string chunk(reinterpret_cast<const char*>(d + 12), 4);
  if (chunk == "VP8X") return {"webp", 1 + le24(d + 24), 1 + le24(d + 27)};
  if (chunk == "VP8L" && d[20] == 0x2F) {
    const uint32_t b = le32(d + 21);
    return {"webp", 1 + (b & 0x3FFF), 1 + ((b >> 14) & 0x3FFF)};
  }
  if (chunk == "VP8 " && d[23] == 0x9D && d[24] == 0x01 && d[25] == 0x2A)
    return {"webp", le16(d + 26) & 0x3FFF, le16(d + 28) & 0x3FFF};
  return {};
}

}  // namespace

ImageHeader read_image_header(const uint8_t* d, size_t n) {
  if (n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return jpeg(d, n);
  if (n >= 24 && d[0] == 0x89 && d[1] == 'P' && d[2] == 'N' && d[3] == 'G' &&
      std::string(reinterpret_cast<const char*>(d + 12), 4) == "IHDR")
    return {"png", be32(d + 16), be32(d + 20)};
  if (n >= 26 && d[0] == 'B' && d[1] == 'M') {
    if (le32(d + 14) == 12) return {"bmp", le16(d + 18), le16(d + 20)};  // OS/2 BITMAPCOREHEADER: 16-bit sizes
    const int64_t h = static_cast<int32_t>(le32(d + 22));                // negative: stored top-down
    return {"bmp", static_cast<int32_t>(le32(d + 18)), h < 0 ? -h : h};
  }
  if (n >= 12 && std::string(reinterpret_cast<const char*>(d), 4) == "RIFF" &&
      std::string(reinterpret_cast<const char*>(d + 8), 4) == "WEBP")
    return webp(d, n);
  if (n >= 8 && ((d[0] == 'I' && d[1] == 'I' && d[2] == 42 && d[3] == 0) ||
                 (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && d[3] == 42)))
    return tiff(d, n);
  return {};
}

int64_t max_image_pixels() {
  static const int64_t budget = env_integer("DUL_MAX_IMAGE_PIXELS", 4096LL * 4096LL, 1, int64_t{1} << 40);
  return budget;
}

void check_image_budget(const std::string& path, const ImageHeader& h) {
  if (h.format.empty()) return;
  if (h.format == "jpeg" && h.height == 0 && h.width > 0)
    return;  // the height follows the first scan (DNL): the decoder's
  if (h.width <= 0 || h.height <= 0)
    throw FormatError(
        fmt::format("{}: the {} header declares an empty image ({} x {})", path, h.format, h.width, h.height));
  const int64_t budget = max_image_pixels();
  if (h.width > budget / h.height)
    throw FormatError(
        fmt::format("{}: the {} header declares {} x {} pixels, over the budget of {} "
                    "(DUL_MAX_IMAGE_PIXELS raises it)",
                    path, h.format, h.width, h.height, budget));
}

}  // namespace dul
