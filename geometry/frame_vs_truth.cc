#include "geometry/frame_vs_truth.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "core/error.h"
#include "geometry/robust_stats.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

Eigen::Matrix3d rotation_of(const colmap::Image& im) {
  const auto r = im.rotation();
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return m;
}

Eigen::Vector3d center_of(const colmap::Image& im) {
  const auto c = im.center();
  return {c[0], c[1], c[2]};
}

Eigen::Vector3d vec3(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

}  // namespace

nlohmann::json FrameVsTruth::json() const {
  return {{"cameras", cameras},
          {"turn_deg", turn_deg},
          {"scale", scale},
          {"offset_m", offset_m},
          {"center_error_rel", center_error_rel},
          {"center_error_m", center_error_m},
          {"rotation_error_deg", rotation_error_deg}};
}

FrameVsTruth frame_vs_truth(const nlohmann::json& sidecar, const colmap::Model& poses, const colmap::Model& truth,
                            const std::array<double, 2>& satellite_center) {
  std::map<std::string, const colmap::Image*> true_by_name;
  for (const auto& [id, im] : truth.images) true_by_name[fs::path(im.name).filename().string()] = &im;
  std::vector<const colmap::Image*> rec, tru;
  for (const auto& [id, im] : poses.images) {
    auto it = true_by_name.find(fs::path(im.name).filename().string());
    if (it != true_by_name.end()) {
      rec.push_back(&im);
      tru.push_back(it->second);
    }
  }
  if (rec.size() < 3)
    throw Error("frame_vs_truth: " + std::to_string(rec.size()) + " cameras match the truth (need 3)");
  const auto n = static_cast<Eigen::Index>(rec.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    src.col(k) = center_of(*rec[static_cast<size_t>(k)]);
    dst.col(k) = center_of(*tru[static_cast<size_t>(k)]);
  }
  // truth = s R model + t
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, true);
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  const double s = std::cbrt(sR.determinant());
  const Eigen::Matrix3d R = sR / s;
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();

  FrameVsTruth f;
  f.cameras = static_cast<int>(n);
  // The cameras' error after the alignment, against their spread about the look-at point.
  Eigen::Vector3d mean = dst.rowwise().mean();
  std::vector<double> dist, rot;
  double sq = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    sq += (s * R * src.col(k) + t - dst.col(k)).squaredNorm();
    dist.push_back((dst.col(k) - mean).norm());
    const Eigen::Matrix3d rec_in_truth = rotation_of(*rec[static_cast<size_t>(k)]) * R.transpose();
    const Eigen::Matrix3d d = rotation_of(*tru[static_cast<size_t>(k)]).transpose() * rec_in_truth;
    rot.push_back(std::acos(std::clamp((d.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI);
  }
  f.center_error_m = std::sqrt(sq / static_cast<double>(n));
  f.center_error_rel = f.center_error_m / std::max(1e-9, median(dist));
  f.rotation_error_deg = median(rot);

  // The prompt: columns run along u, its centre at center_uv_m (prompt metres) from the plane's
  // origin (model units). Prompt metres = model units x scale_to_m.
  const auto& plane = sidecar.at("plane");
  const double to_m = sidecar.at("scale_to_m").get<double>();
  const Eigen::Vector3d u = vec3(plane.at("u")), nrm = vec3(plane.at("normal"));
  const Eigen::Vector3d v = nrm.cross(u);
  const Eigen::Vector3d origin = vec3(plane.at("origin_model"));
  const auto& c = sidecar.at("center_uv_m");
  const Eigen::Vector3d centre = origin + (c.at(0).get<double>() * u + c.at(1).get<double>() * v) / to_m;
  const Eigen::Vector3d u_world = R * u, centre_world = s * R * centre + t;
  f.turn_deg = std::atan2(u_world[1], u_world[0]) * 180 / M_PI;
  f.scale = s / to_m;
  f.offset_m = std::hypot(centre_world[0] - satellite_center[0], centre_world[1] - satellite_center[1]);
  return f;
}

}  // namespace dul
