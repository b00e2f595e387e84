// The TorchScript inpainter path with LaMa's conventions: scripts/export_lama.py writes a tiny
// generator inside the export wrapper, and its --run mode (LaMa's predict.py: symmetric padding
// to 8, crop back) is the reference for dul's inpaint_holes on the same image and mask.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/formats/npy.h"
#include "geometry/finishing.h"
#include "tests/test_util.h"

namespace dul {
namespace {

TEST(LamaInpainter, MatchesTheExportScriptsPredictConvention) {
  if (!test::have_python_torch()) GTEST_SKIP() << "needs Debian's python3-torch";
  test::TempDir d;
  const std::string script = test::source_path("scripts/export_lama.py");
  ASSERT_EQ(test::run_python(script, {"--tiny", d.file("lama.pt")}), 0);

  // 30 x 22: neither side a multiple of 8, so the padding is exercised.
  const int H = 30, W = 22;
  cv::Mat bgr(H, W, CV_8UC3), holes(H, W, CV_8U, cv::Scalar(0));
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c)
      bgr.at<cv::Vec3b>(r, c) = cv::Vec3b((r * 7 + c) % 256, (r * 3 + c * 11) % 256, (r * c) % 256);
  holes(cv::Rect(3, 5, 6, 7)).setTo(255);
  holes(cv::Rect(W - 4, H - 3, 4, 3)).setTo(255);  // a hole at the padded corner
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  std::vector<float> rgbf(rgb.data, rgb.data + rgb.total() * 3);  // continuous rows of W x 3
  std::vector<float> maskf(holes.data, holes.data + holes.total());
  write_npy_f32(d.file("image.npy"), rgbf.data(), {H, W, 3});
  write_npy_f32(d.file("mask.npy"), maskf.data(), {H, W});
  ASSERT_EQ(test::run_python(script,
                             {"--run", d.file("lama.pt"), d.file("image.npy"), d.file("mask.npy"), d.file("ref.npy")}),
            0);
  const NpyArray ref = read_npy(d.file("ref.npy"));
  ASSERT_EQ(ref.shape, (std::vector<int64_t>{H, W, 3}));

  FinishOptions o;
  o.inpaint = InpaintMethod::TorchScript;
  o.inpaint_model = d.file("lama.pt");
  const cv::Mat out = inpaint_holes(bgr, holes, o);
  int changed = 0;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c)
      for (int k = 0; k < 3; ++k) {
        const int got = out.at<cv::Vec3b>(r, c)[2 - k];  // BGR
        if (holes.at<uint8_t>(r, c)) {
          const float want = ref.f32[static_cast<size_t>((r * W + c) * 3 + k)];
          EXPECT_LE(std::abs(got - want), 0.5 + 1e-3) << "r " << r << " c " << c << " k " << k;
          changed += got != bgr.at<cv::Vec3b>(r, c)[2 - k];
        } else {
          EXPECT_EQ(got, bgr.at<cv::Vec3b>(r, c)[2 - k]);
        }
      }
  EXPECT_GT(changed, 0);

  // Without the padding the generator cannot keep the size: the error names the file and the input.
  o.inpaint_pad_multiple = 1;
  try {
    inpaint_holes(bgr, holes, o);
    FAIL() << "expected a FormatError";
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(o.inpaint_model), std::string::npos) << what;
    EXPECT_NE(what.find("22 x 30"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace dul
