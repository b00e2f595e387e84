// The image header reader against real encoders (OpenCV's JPEG, PNG, BMP, WebP and TIFF
// writers): the size it reads is the size they wrote, and cut-short headers give nothing.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/image_header.h"

namespace dul {
namespace {

TEST(ImageHeader, ReadsTheSizeEveryEncoderWrote) {
  const cv::Mat img(37, 53, CV_8UC3, cv::Scalar(20, 90, 200));
  for (const std::string ext : {".jpg", ".png", ".bmp", ".webp", ".tiff"}) {
    SCOPED_TRACE(ext);
    std::vector<uchar> bytes;
    bool ok = false;
    try {
      ok = cv::imencode(ext, img, bytes);
    } catch (const cv::Exception&) {
    }
    if (!ok) {
      GTEST_LOG_(INFO) << "this OpenCV cannot write " << ext;
      continue;
    }
    const ImageHeader h = read_image_header(bytes.data(), bytes.size());
    EXPECT_FALSE(h.format.empty());
    EXPECT_EQ(h.width, 53);
    EXPECT_EQ(h.height, 37);
    // Cut to 10 bytes the header is not there: unrecognised, left to the decoder.
    EXPECT_EQ(read_image_header(bytes.data(), 10).width, 0);
  }
}

TEST(ImageHeader, TheBudgetRefusesByNameAndSize) {
  const ImageHeader big{"jpeg", 30000, 30000};
  try {
    check_image_budget("x.jpg", big);
    ADD_FAILURE() << "expected an error";
  } catch (const FormatError& e) {
    EXPECT_NE(
        std::string(e.what()).find("x.jpg: the jpeg header declares 30000 x 30000 pixels, over the budget of 16777216"),
        std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(check_image_budget("y.png", {"png", 4096, 4096}));
  EXPECT_THROW(check_image_budget("z.png", {"png", 0, 5}), FormatError);
  EXPECT_NO_THROW(check_image_budget("unknown", {}));
}

}  // namespace
}  // namespace dul
