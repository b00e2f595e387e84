// geometry: depth from the stage-1 reconstruction, where one exists. `dul render-dataset
// --keep-geometry` leaves each place's cloud and poses in <work>/<key>/geometry/{cloud.ply,sparse/}
// (key: the place, or <altitude>_<place>); this source projects the cloud into the view with a
// z-buffer. Views the reconstruction did not register get no map (masked downstream).
#include <filesystem>
#include <list>
#include <map>
#include <mutex>
#include "core/registry/build_context.h"
#include "priors/geometry_prior_options.h"

#include <opencv2/imgproc.hpp>

#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "priors/depth_normalize.h"
#include "priors/prior_source.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

struct PlaceGeometry {
  PointCloud cloud;
  colmap::Model model;
};

class GeometryPrior final : public PriorSource {
 public:
  explicit GeometryPrior(GeometryPriorOptions o) : o_(std::move(o)) {}

  std::optional<PriorMap> compute(const PriorInput& in) override {
    const std::string key = in.altitude ? std::to_string(in.altitude) + "_" + in.place : in.place;
    std::shared_ptr<const PlaceGeometry> g = load(key);
    if (!g) return std::nullopt;
    const colmap::Image* pose = nullptr;
    for (const auto& [id, im] : g->model.images)
      if (fs::path(im.name).filename() == fs::path(in.image).filename()) pose = &im;
    if (!pose) return std::nullopt;
    const colmap::Camera& cam = g->model.cameras.at(pose->camera_id);
    const auto R = pose->rotation();
    const double sx = in.bgr.cols / static_cast<double>(cam.width), sy = in.bgr.rows / static_cast<double>(cam.height);
    cv::Mat z(in.bgr.rows, in.bgr.cols, CV_32F, cv::Scalar(0));
    for (const auto& p : g->cloud.xyz) {
      const double xc = R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + pose->t[0];
      const double yc = R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + pose->t[1];
      const double zc = R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + pose->t[2];
      if (zc <= 0) continue;
      const int u = static_cast<int>((cam.fx() * xc / zc + cam.cx()) * sx),
                v = static_cast<int>((cam.fy() * yc / zc + cam.cy()) * sy);
      if (u < 0 || v < 0 || u >= z.cols || v >= z.rows) continue;
      float& d = z.at<float>(v, u);
      if (d == 0 || zc < d) d = static_cast<float>(zc);
    }
    if (o_.fill_px > 0) {
      // Gaps: the nearest surface around (a min filter over valid depths).
      cv::Mat big = z.clone();
      big.setTo(1e30f, z == 0);
      cv::Mat eroded;
      cv::erode(big, eroded,
                cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * o_.fill_px + 1, 2 * o_.fill_px + 1)));
      eroded.copyTo(z, z == 0);
      z.setTo(0, z > 1e29f);
    }
    PriorMap m;
    m.map = normalize_depth(z, DepthNorm::MinMax, "depth", m.meta);
    m.meta["source"] = "stage-1 reconstruction " + key;
    m.meta["units_of_min_max"] = "the reconstruction's units";
    return m;
  }

 private:
  std::shared_ptr<const PlaceGeometry> load(const std::string& key) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    const fs::path dir = fs::path(o_.work_root) / key / "geometry";
    std::shared_ptr<PlaceGeometry> g;
    if (fs::exists(dir / "cloud.ply") && fs::exists(dir / "sparse")) {
      g = std::make_shared<PlaceGeometry>();
      g->cloud = read_ply((dir / "cloud.ply").string());
      g->model = colmap::read_model((dir / "sparse").string());
    }
    cache_[key] = g;
    order_.push_back(key);
    if (order_.size() > 4) {  // places are visited in order: keep only the last few
      cache_.erase(order_.front());
      order_.pop_front();
    }
    return g;
  }

  GeometryPriorOptions o_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<const PlaceGeometry>> cache_;
  std::list<std::string> order_;
};

const Registration<PriorFamily, GeometryPriorOptions> kGeometry(kGeometrySchema,
                                                                [](const GeometryPriorOptions& o, BuildContext& ctx) {
                                                                  prior_kind(ctx, "geometry", {kPriorDepth});
                                                                  return std::make_shared<GeometryPrior>(o);
                                                                });

}  // namespace
}  // namespace dul
