// Relative depth to the 16-bit prior format: values in [1, 65535], 0 where invalid, with the
// normalisation recorded in the sidecar so that consumers (stage 1's depth fusion) know the space.
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/config/fields.h"

namespace dul {

enum class DepthNorm { MinMax, ScaleShiftInvariant };
inline const EnumTable<DepthNorm>& enum_table(DepthNorm) {
  static const EnumTable<DepthNorm> t = {{"min_max", DepthNorm::MinMax}, {"ssi", DepthNorm::ScaleShiftInvariant}};
  return t;
}

// `values`: CV_32F, 0 or non-finite = invalid. `space`: "depth" or "inverse_depth".
// min_max maps [min, max] to [0, 1]; ssi (as MiDaS) subtracts the median, divides by the mean
// absolute deviation, and maps [-3, 3] to [0, 1].
cv::Mat normalize_depth(const cv::Mat& values, DepthNorm norm, const std::string& space, nlohmann::json& meta);

}  // namespace dul
