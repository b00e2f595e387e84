// Which inpainter fills an orthophoto's holes with something like ground: each method fills
// known pixels hidden under a copy of the image's own hole mask, moved onto covered ground,
// and is scored there against the pixels it could not see, with Telea (the default) as the
// baseline in the same process. Scores: mean absolute error (BGR levels) and texture kept, the
// fill's mean gradient magnitude over the truth's (a smear is near 0, a true fill near 1).
//   bench/inpaint_bench DIR...   each DIR holds raw.png and holes.png (`dul render --debug`'s
//                                 work folder debug/); bench/inpaint_real_places.sh makes them.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bench/bench_util.h"
#include "core/io/image_io.h"
#include "geometry/finishing.h"

using namespace dul;

namespace {

struct Case {
  std::string name;
  cv::Mat truth, holes, test;  // test: known pixels hidden from the inpainter
};

// The image's own holes moved by a third of its size each way (wrapping), where they cover
// known pixels: holes of the shapes this image has, over ground whose truth is known.
cv::Mat moved_holes(const cv::Mat& holes, int k) {
  cv::Mat moved(holes.size(), CV_8U);
  const int dx = holes.cols * k / 3, dy = holes.rows * (3 - k) / 3;
  for (int y = 0; y < holes.rows; ++y)
    for (int x = 0; x < holes.cols; ++x)
      moved.at<uint8_t>(y, x) = holes.at<uint8_t>((y + dy) % holes.rows, (x + dx) % holes.cols);
  cv::Mat known;
  cv::compare(holes, 0, known, cv::CMP_EQ);
  cv::Mat test;
  cv::bitwise_and(moved, known, test);
  return test;
}

double mean_gradient(const cv::Mat& bgr, const cv::Mat& where) {
  cv::Mat gray, gx, gy, mag;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  gray.convertTo(gray, CV_32F);
  cv::Sobel(gray, gx, CV_32F, 1, 0);
  cv::Sobel(gray, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, mag);
  cv::Mat inner;
  cv::erode(where, inner, cv::Mat());  // the mask's own edge is no texture of the fill
  return cv::mean(mag, inner.empty() || cv::countNonZero(inner) == 0 ? where : inner)[0];
}

}  // namespace

int main(int argc, char** argv) {
  bench::setup_threads();
  if (argc < 2) {
    fmt::print(stderr, "usage: inpaint_bench DIR... (each with raw.png and holes.png)\n");
    return 2;
  }
  std::vector<Case> cases;
  for (int i = 1; i < argc; ++i)
    for (int k = 1; k <= 2; ++k) {
      Case c;
      c.name = fmt::format("{} (shift {})", argv[i], k);
      c.truth = read_image(std::string(argv[i]) + "/raw.png", cv::IMREAD_COLOR);
      c.holes = read_image(std::string(argv[i]) + "/holes.png", cv::IMREAD_GRAYSCALE);
      c.test = moved_holes(c.holes, k);
      cases.push_back(c);
    }
  std::vector<std::pair<std::string, InpaintMethod>> methods = {{"telea", InpaintMethod::Telea},
                                                                {"navier_stokes", InpaintMethod::NavierStokes},
                                                                {"shiftmap", InpaintMethod::ShiftMap},
                                                                {"fsr_fast", InpaintMethod::FsrFast},
                                                                {"fsr_best", InpaintMethod::FsrBest}};
  // DUL_INPAINT_METHODS=telea,fsr_fast picks some (telea, the baseline, always runs first).
  if (const char* pick = std::getenv("DUL_INPAINT_METHODS")) {
    const std::string list = std::string(",") + pick + ",";
    std::vector<std::pair<std::string, InpaintMethod>> kept = {methods.front()};
    for (size_t i = 1; i < methods.size(); ++i)
      if (list.find("," + methods[i].first + ",") != std::string::npos) kept.push_back(methods[i]);
    methods = kept;
  }
  bench::Timing base;
  for (const auto& [label, method] : methods) {
    FinishOptions o;
    o.inpaint = method;
    double mae = 0, texture = 0, hidden = 0;
    std::vector<cv::Mat> fills(cases.size());
    // One pass each: the slow methods take minutes, and every method is deterministic.
    const bench::Timing t = bench::measure(
        [&] {
          for (size_t i = 0; i < cases.size(); ++i) {
            cv::Mat all;
            cv::bitwise_or(cases[i].holes, cases[i].test, all);
            fills[i] = inpaint_holes(cases[i].truth, all, o);
          }
        },
        0, 1, /*warmup=*/false);
    for (size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      cv::Mat diff;
      cv::absdiff(fills[i], c.truth, diff);
      const cv::Scalar m = cv::mean(diff, c.test);
      const double n = cv::countNonZero(c.test);
      mae += n * (m[0] + m[1] + m[2]) / 3;
      texture += n * mean_gradient(fills[i], c.test) / std::max(1e-6, mean_gradient(c.truth, c.test));
      hidden += n;
    }
    if (label == "telea") base = t;
    bench::report(label, t, label == "telea" ? nullptr : &base,
                  fmt::format("MAE {:.1f}, texture kept {:.2f}, over {:.0f} hidden pixels of {} cases", mae / hidden,
                              texture / hidden, hidden, cases.size()));
  }
  return 0;
}
