// canny: OpenCV's Canny edges, thresholds from the config or from the image's median intensity
// (the usual 0.66 / 1.33 x median rule), after an optional Gaussian blur.
#include <opencv2/imgproc.hpp>
#include "core/registry/build_context.h"
#include "priors/canny_options.h"

#include "priors/prior_source.h"

namespace dul {
namespace {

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

const Registration<PriorFamily, CannyOptions> kCanny(kCannySchema, [](const CannyOptions& o, BuildContext& ctx) {
  prior_kind(ctx, "canny", {kPriorEdge});
  return std::make_shared<Canny>(o);
});

}  // namespace
}  // namespace dul
