// Image files in and out, with the checks OpenCV leaves out: a truncated JPEG or PNG decodes
// "successfully" with a warning in OpenCV, so the end markers are verified first; every failure
// is a FormatError naming the file and what is wrong. Files are bounded before they are read
// (core/io/bounded_read.h) and images by their declared pixels (core/io/image_header.h). Writes are atomic.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace dul {

// flags as cv::imread (cv::IMREAD_COLOR gives BGR 8-bit, IMREAD_UNCHANGED keeps 16-bit PNGs).
cv::Mat read_image(const std::string& path, int flags);
// Checks the file without decoding it fully: magic, end marker. Throws FormatError.
void check_image_file(const std::string& path);
// Encodes by extension (.jpg/.jpeg with `jpeg_quality`, .png), creates parent folders, atomic.
void write_image(const std::string& path, const cv::Mat& image, int jpeg_quality = 95);

}  // namespace dul
