// ground_truth: the synthetic world's own labels and depth (<root>/synthetic/<place>[/<h>]/),
// as semantic ids (class + 1; sky 0) and normalised depth (min-max, with the metric range in the
// sidecar).
#include <filesystem>
#include "core/registry/build_context.h"
#include "priors/ground_truth_options.h"

#include <opencv2/imgcodecs.hpp>

#include "core/io/image_io.h"
#include "priors/depth_normalize.h"
#include "priors/prior_source.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

class GroundTruth final : public PriorSource {
 public:
  explicit GroundTruth(int kind) : kind_(kind) {}
  std::optional<PriorMap> compute(const PriorInput& in) override {
    fs::path dir = fs::path(in.root) / "synthetic" / in.place;
    if (in.altitude) dir /= std::to_string(in.altitude);
    const std::string stem = fs::path(in.image).stem().string();
    const fs::path file = dir / (kind_ == kPriorDepth ? "depth" : "semantics") / (stem + ".png");
    if (in.root.empty() || !fs::exists(file)) return std::nullopt;
    const cv::Mat raw = read_image(file.string(), cv::IMREAD_UNCHANGED);
    PriorMap m;
    if (kind_ == kPriorSemantic) {
      m.map = cv::Mat(raw.size(), CV_8U);
      for (int r = 0; r < raw.rows; ++r)
        for (int c = 0; c < raw.cols; ++c) {
          const uint8_t l = raw.at<uint8_t>(r, c);
          m.map.at<uint8_t>(r, c) = l == 255 ? 0 : static_cast<uint8_t>(l + 1);
        }
      m.meta["source"] = "synthetic ground truth";
      m.meta["ids"] = "class + 1: 1 ground, 2 road, 3 wall, 4 roof, 5 tree, 6 water; 0 sky";
    } else {
      cv::Mat metres;
      raw.convertTo(metres, CV_32F, 0.01);
      m.map = normalize_depth(metres, DepthNorm::MinMax, "depth", m.meta);
      m.meta["source"] = "synthetic ground truth";
      m.meta["units_of_min_max"] = "metres";
    }
    return m;
  }

 private:
  int kind_;
};

const Registration<PriorFamily, NoOptions> kGroundTruth(kGroundTruthSchema, [](const NoOptions&, BuildContext& ctx) {
  return std::make_shared<GroundTruth>(prior_kind(ctx, "ground_truth", {kPriorSemantic, kPriorDepth}));
});

}  // namespace
}  // namespace dul
