// canny: OpenCV's Canny edges, thresholds from the config or from the image's median intensity
// (the usual 0.66 / 1.33 x median rule), after an optional Gaussian blur.
#include <opencv2/imgproc.hpp>

#include "priors/prior_source.h"

namespace dul {
namespace {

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

class Canny final : public PriorSource {
 public:
  explicit Canny(CannyOptions o) : o_(o) {}
  std::optional<PriorMap> compute(const PriorInput& in) override {
    cv::Mat grey;
    cv::cvtColor(in.bgr, grey, cv::COLOR_BGR2GRAY);
    if (o_.blur_sigma > 0) cv::GaussianBlur(grey, grey, cv::Size(0, 0), o_.blur_sigma);
    double lo = o_.low, hi = o_.high;
    if (lo == 0 && hi == 0) {
      std::vector<uint8_t> v(grey.begin<uint8_t>(), grey.end<uint8_t>());
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      const double med = v[v.size() / 2];
      lo = std::max(0.0, (1 - o_.sigma) * med);
      hi = std::min(255.0, (1 + o_.sigma) * med);
    }
    PriorMap m;
    cv::Canny(grey, m.map, lo, hi, o_.aperture, o_.l2_gradient);
    return m;
  }

 private:
  CannyOptions o_;
};

const Registration<PriorFamily, CannyOptions> kCanny(
    "canny", "OpenCV Canny edges, thresholds fixed or from the median intensity", [](const CannyOptions& o, BuildContext& ctx) {
      prior_kind(ctx, "canny", {kPriorEdge});
      return std::make_shared<Canny>(o);
    });

}  // namespace
}  // namespace dul
