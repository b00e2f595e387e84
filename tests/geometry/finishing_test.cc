// Stage 1's finishing: a TorchScript inpainter fills only the holes; harmonisation moves the
// colours towards the reference's.
#include <gtest/gtest.h>

#include <torch/script.h>

#include <opencv2/core.hpp>

#include "core/error.h"
#include "geometry/finishing.h"
#include "tests/test_util.h"

namespace dul {
namespace {

TEST(Stage1, TorchScriptInpainterFillsOnlyTheHoles) {
  test::TempDir d;
  torch::jit::Module m("inpainter");
  m.define(R"(
    def forward(self, image, mask):
        return image * (1 - mask) + 0.5 * mask
  )");
  m.save(d.file("inpaint.pt"));
  cv::Mat img(16, 16, CV_8UC3, cv::Scalar(10, 20, 30)), holes(16, 16, CV_8U, cv::Scalar(0));
  holes(cv::Rect(4, 4, 3, 3)).setTo(255);
  FinishOptions o;
  o.inpaint = InpaintMethod::TorchScript;
  o.inpaint_model = d.file("inpaint.pt");
  const cv::Mat out = inpaint_holes(img, holes, o);
  EXPECT_EQ(out.at<cv::Vec3b>(5, 5), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  o.inpaint_model = d.file("missing.pt");
  EXPECT_THROW(inpaint_holes(img, holes, o), FormatError);
}

// xphoto's inpainters take the mask the other way round (non-zero = known): each fills the hole
// with the stripes around it and leaves every known pixel as it was.
TEST(Stage1, TheXphotoInpaintersFillTheHoleAndKeepTheRest) {
  cv::Mat img(48, 48, CV_8UC3), holes(48, 48, CV_8U, cv::Scalar(0));
  for (int y = 0; y < img.rows; ++y) img.row(y).setTo((y / 4) % 2 ? cv::Scalar(200, 60, 30) : cv::Scalar(30, 90, 220));
  const cv::Mat truth = img.clone();
  holes(cv::Rect(18, 18, 8, 8)).setTo(255);
  img.setTo(cv::Scalar(0, 0, 0), holes);
  for (InpaintMethod m : {InpaintMethod::FsrFast, InpaintMethod::ShiftMap}) {
    FinishOptions o;
    o.inpaint = m;
    const cv::Mat out = inpaint_holes(img, holes, o);
    cv::Mat known;
    cv::compare(holes, 0, known, cv::CMP_EQ);
    cv::Mat diff;
    cv::absdiff(out, truth, diff);
    EXPECT_EQ(cv::norm(diff, cv::NORM_INF, known), 0.0) << static_cast<int>(m);  // known pixels kept
    EXPECT_LT(cv::mean(diff, holes)[0], 40.0) << static_cast<int>(m);            // the hole is no black square
  }
}

TEST(Stage1, HarmonisationMovesColoursTowardsTheReference) {
  cv::Mat ref(32, 32, CV_8UC3, cv::Scalar(40, 120, 60)), img(32, 32, CV_8UC3, cv::Scalar(200, 180, 160));
  cv::randn(ref, cv::Scalar(40, 120, 60), cv::Scalar(10, 10, 10));
  cv::randn(img, cv::Scalar(200, 180, 160), cv::Scalar(20, 20, 20));
  const ColorStats stats = color_stats({ref});
  for (HarmonizeMethod m : {HarmonizeMethod::MeanStd, HarmonizeMethod::Histogram}) {
    const ColorStats after = color_stats({harmonize(img, stats, m, 1.0)});
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(after.mean[k], stats.mean[k], 6.0) << k;
  }
  EXPECT_EQ(cv::norm(harmonize(img, stats, HarmonizeMethod::None, 1.0), img), 0);
}

}  // namespace
}  // namespace dul
