#include "priors/depth_normalize.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dul {

cv::Mat normalize_depth(const cv::Mat& values, DepthNorm norm, const std::string& space, nlohmann::json& meta) {
  std::vector<float> v;
  for (int r = 0; r < values.rows; ++r)
    for (int c = 0; c < values.cols; ++c) {
      const float x = values.at<float>(r, c);
      if (std::isfinite(x) && x != 0) v.push_back(x);
    }
  cv::Mat out(values.size(), CV_16U, cv::Scalar(0));
  meta["space"] = space;
  meta["normalization"] = norm == DepthNorm::MinMax ? "min_max" : "ssi";
  meta["encoding"] = "uint16: 1 + round(value * 65534); 0 invalid";
  if (v.empty()) return out;
  double a = 0, b = 1;  // value = (x - a) / b, clipped to [0, 1]
  if (norm == DepthNorm::MinMax) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    a = *lo;
    b = std::max(1e-12, static_cast<double>(*hi - *lo));
    meta["min"] = *lo;
    meta["max"] = *hi;
  } else {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    const double med = v[v.size() / 2];
    double mad = 0;
    for (float x : v) mad += std::abs(x - med);
    mad = std::max(1e-12, mad / v.size());
    a = med - 3 * mad;
    b = 6 * mad;
    meta["median"] = med;
    meta["mean_abs_dev"] = mad;
  }
  for (int r = 0; r < values.rows; ++r)
    for (int c = 0; c < values.cols; ++c) {
      const float x = values.at<float>(r, c);
      if (!std::isfinite(x) || x == 0) continue;
      const double t = std::clamp((x - a) / b, 0.0, 1.0);
      out.at<uint16_t>(r, c) = static_cast<uint16_t>(1 + std::lround(t * 65534));
    }
  return out;
}

}  // namespace dul
