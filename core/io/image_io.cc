// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/io/image_io.h"

#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/bounded_read.h"
#include "core/io/image_header.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::vector<uint8_t> read_bytes(const std::string& path) {
  return read_bounded_bytes(path, kMaxImageFileBytes, "image file");
}

void check_bytes(const std::string& path, const std::vector<uint8_t>& b) {
  if (b.empty()) throw FormatError(path + ": empty image file");
  const ImageHeader h = read_image_header(b.data(), b.size());
  // Only formats whose size is known before decoding reach the decoder (the budget holds for all).
  if (h.format.empty())
    throw FormatError(path +
                      ": not a JPEG, PNG, BMP, WebP or TIFF image whose size its header gives (unknown format, or a "
                      "header cut short)");
  check_image_budget(path, h);
  const bool jpeg = b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF;
  const bool png = b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G';
  if (jpeg) {
    // The end-of-image marker (0xFF 0xD9 appears nowhere else in the entropy-coded data);
    // some writers pad a few bytes after it.
    size_t end = b.size();
    while (end > 2 && b[end - 1] == 0) --end;
    bool found = false;
    for (size_t k = end > 64 ? end - 64 : 0; k + 1 < end; ++k)
      if (b[k] == 0xFF && b[k + 1] == 0xD9) found = true;
    if (!found) throw FormatError(path + ": truncated JPEG (no end-of-image marker)");
  } else if (png) {
    const char* iend = "IEND";
    if (b.size() < 20 || !std::equal(iend, iend + 4, b.end() - 8))
      throw FormatError(path + ": truncated PNG (no IEND chunk at the end)");
  }
}

}  // namespace

void check_image_file(const std::string& path) { check_bytes(path, read_bytes(path)); }

cv::Mat read_image(const std::string& path, int flags) {
  const std::vector<uint8_t> b = read_bytes(path);
  check_bytes(path, b);
  cv::Mat img;
  try {
    img = cv::imdecode(b, flags);
  } catch (const cv::Exception& e) {
    throw FormatError(path + ": cannot decode image: " + e.what());
  }
  if (img.empty()) throw FormatError(path + ": cannot decode image (corrupt or unsupported format)");
  return img;
}

void write_image(const std::string& path, const cv::Mat& image, int jpeg_quality) {
  const std::string ext = fs::path(path).extension().string();
  std::vector<int> params;
  std::string enc_ext = ext;
  if (ext == ".jpg" || ext == ".jpeg" || ext == ".JPG" || ext == ".JPEG") {
    params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
    enc_ext = ".jpg";
  } else if (ext == ".png" || ext == ".PNG") {
    params = {cv::IMWRITE_PNG_COMPRESSION, 3};
    enc_ext = ".png";
  }
  std::vector<uint8_t> bytes;
  if (!cv::imencode(enc_ext, image, bytes, params)) throw Error(path + ": cannot encode image as " + ext);
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace dul
