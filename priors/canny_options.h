// The options and schemas of priors/canny.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

struct CannyOptions {
  double low = 0, high = 0;  // 0, 0: automatic from the median
  double sigma = 0.33;       // automatic thresholds: (1 -/+ sigma) x median
  double blur_sigma = 1.0;   // Gaussian blur before the detector (0: none)
  int aperture = 3;
  bool l2_gradient = true;
  template <class V>
  void visit(V& v) {
    v("low", low, "lower hysteresis threshold (0 with high 0: automatic from the median intensity)");
    v("high", high, "upper hysteresis threshold");
    v("sigma", sigma, "automatic thresholds: (1 - sigma) and (1 + sigma) x the median intensity");
    v("blur_sigma", blur_sigma, "Gaussian blur sigma before edge detection (px; 0: none)");
    v("aperture", aperture, "Sobel aperture: 3, 5 or 7");
    v("l2_gradient", l2_gradient, "use the L2 gradient norm");
  }
  void validate() const {
    require(aperture == 3 || aperture == 5 || aperture == 7, "aperture", "must be 3, 5 or 7, got {}", aperture);
    require(low >= 0 && high >= low, "high", "needs 0 <= low <= high");
    require(sigma >= 0, "sigma", "must be >= 0, got {}", sigma);
    require(blur_sigma >= 0, "blur_sigma", "must be >= 0 (0: none), got {}", blur_sigma);
  }
};

inline const PluginSchema<CannyOptions> kCannySchema(
    "prior", "canny", "OpenCV Canny edges, thresholds fixed or from the median intensity");

}  // namespace dul
