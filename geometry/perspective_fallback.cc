#include "geometry/perspective_fallback.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace fs = std::filesystem;

namespace dul {

namespace {
constexpr double kDeg = M_PI / 180.0;
}

ViewMeta meta_from_pose(const colmap::Camera& cam, const colmap::Image& pose, double ground_z) {
  ViewMeta m;
  const auto R = pose.rotation();
  const auto C = pose.center();
  const double fx = R[6], fy = R[7], fz = R[8];  // forward axis in world coordinates (third row)
  m.pitch_deg = std::asin(std::clamp(-fz, -1.0, 1.0)) / kDeg;
  m.altitude_m = C[2] - ground_z;
  m.fov_deg = 2 * std::atan(0.5 * cam.width / cam.fx()) / kDeg;
  m.yaw_deg = std::atan2(fy, fx) / kDeg;
  m.has_yaw = std::hypot(fx, fy) > 1e-6;
  m.source = "pose";
  return m;
}

ViewMeta meta_from_sidecar(const std::string& image, const FallbackOptions& o) {
  ViewMeta m;
  m.pitch_deg = o.pitch_deg;
  m.altitude_m = o.altitude_m;
  m.fov_deg = o.fov_deg;
  const fs::path side = fs::path(image).replace_extension(".json");
  if (!fs::exists(side)) return m;
  std::ifstream in(side);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw FormatError(side.string() + ": bad view metadata JSON: " + e.what());
  }
  m.pitch_deg = j.value("pitch_deg", m.pitch_deg);
  m.altitude_m = j.value("altitude_m", m.altitude_m);
  m.fov_deg = j.value("fov_deg", m.fov_deg);
  if (j.contains("yaw_deg")) {
    m.yaw_deg = j["yaw_deg"].get<double>();
    m.has_yaw = true;
  }
  m.source = "metadata";
  return m;
}

size_t most_nadir(const std::vector<ViewMeta>& metas) {
  size_t best = 0;
  for (size_t k = 1; k < metas.size(); ++k)
    if (metas[k].pitch_deg > metas[best].pitch_deg) best = k;
  return best;
}

Orthorectified orthorectify(const cv::Mat& image, const ViewMeta& m, const FallbackOptions& o) {
  const double th = std::clamp(m.pitch_deg, 5.0, 90.0) * kDeg, h = m.altitude_m;
  const double fx = 0.5 * image.cols / std::tan(0.5 * m.fov_deg * kDeg), fy = fx;
  const double cx = 0.5 * image.cols, cy = 0.5 * image.rows;
  // Local frame: camera above the origin at height h, looking along +y, pitched down by th.
  const double D = h / std::sin(th);
  const double yc = th >= M_PI / 2 - 1e-9 ? 0.0 : h / std::tan(th);
  const double extent = o.extent_factor * 2 * D * std::tan(0.5 * m.fov_deg * kDeg);
  const int N = o.size_px;
  Orthorectified out;
  out.gsd_m = extent / N;
  cv::Mat mapx(N, N, CV_32F), mapy(N, N, CV_32F);
  out.holes = cv::Mat(N, N, CV_8U, cv::Scalar(0));
  const double yaw = m.yaw_deg * kDeg;
  const double fwx = std::cos(yaw), fwy = std::sin(yaw), rx = std::sin(yaw), ry = -std::cos(yaw);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const double a = (i + 0.5 - 0.5 * N) * out.gsd_m, b = (0.5 * N - j - 0.5) * out.gsd_m;
      double x, y;
      if (m.has_yaw) {
        // Output axes are east (a) and north (b); express the offset in the camera's local frame.
        x = a * rx + b * ry;
        y = a * fwx + b * fwy;
      } else {
        x = a;
        y = b;
      }
      y += yc;
      // p_cam = R (X - C) with rows right (1,0,0), down (0,-sin,-cos), forward (0,cos,-sin).
      const double pcx = x, pcy = -y * std::sin(th) + h * std::cos(th), pcz = y * std::cos(th) + h * std::sin(th);
      float u = -1, v = -1;
      if (pcz > 1e-6) {
        u = static_cast<float>(fx * pcx / pcz + cx - 0.5);
        v = static_cast<float>(fy * pcy / pcz + cy - 0.5);
      }
      mapx.at<float>(j, i) = u;
      mapy.at<float>(j, i) = v;
      if (u < 0 || v < 0 || u > image.cols - 1 || v > image.rows - 1) out.holes.at<uint8_t>(j, i) = 255;
    }
  cv::remap(image, out.image, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace dul
