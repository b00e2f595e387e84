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
