// Turns of an image about its centre, counter-clockwise on screen, the border reflected (no
// blank corners): for cv::Mat images (the reader, prompt registration) and for batches of tensors
// (descriptors at several turns, retrieval/turns.h). Both give the same turn.
#pragma once

#include <vector>

#include <torch/types.h>
#include <opencv2/core.hpp>

namespace dul {

// `turns` angles from 0, evenly spaced over 360 degrees.
std::vector<double> turn_angles(int turns);

// The images [B, C, H, W] turned by `deg` about their centre, bilinear.
torch::Tensor turn_images(const torch::Tensor& x, double deg);
// The cv::Mat twin (OpenCV's rotation, BORDER_REFLECT).
cv::Mat turn_image(const cv::Mat& img, double deg);

}  // namespace dul
