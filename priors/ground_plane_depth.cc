// ground_plane: a relative depth prior without any model file: the depth of a flat ground seen
// by a camera pitched down by pitch_deg (from the image's <image>.json sidecar when present,
// else the config), i.e. inverse depth linear in the image row. It knows nothing of buildings
// and is far weaker than Depth-Anything-v2 (use the torchscript source when you have it); it
// gives the model the view's near-far layout, and lets the pipeline run with no model at all.
#include <cmath>
#include <filesystem>
#include <fstream>
#include "core/registry/build_context.h"
#include "priors/ground_plane_depth_options.h"

#include <nlohmann/json.hpp>

#include "priors/depth_normalize.h"
#include "priors/prior_source.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

class GroundPlaneDepth final : public PriorSource {
 public:
  explicit GroundPlaneDepth(GroundPlaneDepthOptions o) : o_(o) {}
  std::optional<PriorMap> compute(const PriorInput& in) override {
    double pitch = o_.pitch_deg, fov = o_.fov_deg;
    const fs::path side = fs::path(in.image).replace_extension(".json");
    if (fs::exists(side)) {
      std::ifstream f(side);
      nlohmann::json j;
      try {
        f >> j;
        pitch = j.value("pitch_deg", pitch);
        fov = j.value("fov_deg", fov);
      } catch (const std::exception&) {
      }
    }
    const double th = pitch * M_PI / 180, focal = 0.5 * in.bgr.cols / std::tan(0.5 * fov * M_PI / 180);
    cv::Mat inv(in.bgr.size(), CV_32F, cv::Scalar(0));
    for (int r = 0; r < inv.rows; ++r) {
      const double y = (r + 0.5 - 0.5 * inv.rows) / focal;
      const double s = std::sin(th) + y * std::cos(th);       // inverse depth x camera height
      if (s > 1e-6) inv.row(r).setTo(static_cast<float>(s));  // rows above the horizon stay invalid
    }
    PriorMap m;
    m.map = normalize_depth(inv, DepthNorm::MinMax, "inverse_depth", m.meta);
    m.meta["source"] = "flat-ground model";
    m.meta["pitch_deg"] = pitch;
    m.meta["fov_deg"] = fov;
    return m;
  }

 private:
  GroundPlaneDepthOptions o_;
};

const Registration<PriorFamily, GroundPlaneDepthOptions> kGroundPlane(kGroundPlaneSchema,
                                                                      [](const GroundPlaneDepthOptions& o,
                                                                         BuildContext& ctx) {
                                                                        prior_kind(ctx, "ground_plane", {kPriorDepth});
                                                                        return std::make_shared<GroundPlaneDepth>(o);
                                                                      });

}  // namespace
}  // namespace dul
