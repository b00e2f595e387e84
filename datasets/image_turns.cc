#include "datasets/image_turns.h"

#include <cmath>
#include <string>

#include <torch/torch.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace dul {

std::vector<double> turn_angles(int turns) {
  if (turns < 1 || turns > 360) throw Error("turns: expected 1 to 360, got " + std::to_string(turns));
  std::vector<double> out;
  for (int k = 0; k < turns; ++k) out.push_back(360.0 * k / turns);
  return out;
}

torch::Tensor turn_images(const torch::Tensor& x, double deg) {
  if (deg == 0) return x;
  namespace F = torch::nn::functional;
  const double a = deg * M_PI / 180, c = std::cos(a), s = std::sin(a);
  const double aspect = static_cast<double>(x.size(2)) / static_cast<double>(x.size(3));  // H / W
  // affine_grid maps each output point (normalised coordinates, y down) to where it samples:
  // the inverse of OpenCV's counter-clockwise forward rotation, with the aspect in between.
  const torch::Tensor theta = torch::tensor({c, -s * aspect, 0.0, s / aspect, c, 0.0}, x.options().dtype(torch::kFloat))
                                  .view({1, 2, 3})
                                  .expand({x.size(0), 2, 3});
  const torch::Tensor grid = F::affine_grid(theta, x.sizes(), false);
  return F::grid_sample(
             x.to(torch::kFloat), grid,
             F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kReflection).align_corners(false))
      .to(x.dtype());
}

cv::Mat turn_image(const cv::Mat& img, double deg) {
  if (deg == 0) return img;
  const cv::Point2f centre(0.5f * static_cast<float>(img.cols) - 0.5f, 0.5f * static_cast<float>(img.rows) - 0.5f);
  cv::Mat out;
  cv::warpAffine(img, out, cv::getRotationMatrix2D(centre, deg, 1.0), img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

}  // namespace dul
