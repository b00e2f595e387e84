// The perspective fallback: when no reconstruction holds, orthorectify the most nadir-looking
// view through the ground-plane homography given by its pitch and altitude (from the view's
// known pose, a <image>.json sidecar {"pitch_deg", "altitude_m", "fov_deg", "yaw_deg"}, or the
// config's defaults). With a known yaw the result is north-up; without one, "up" is the
// camera's forward direction.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/config/fields.h"
#include "core/formats/colmap_model.h"

namespace dul {

struct FallbackOptions {
  double pitch_deg = 45;       // below the horizon, when unknown
  double altitude_m = 150;     // above the ground, when unknown
  double fov_deg = 60;         // horizontal field of view, when the camera is unknown
  double extent_factor = 1.0;  // ground side = factor x the width seen at the image centre
  int size_px = 512;           // orthorectified size before finishing
  template <class V>
  void visit(V& v) {
    v("pitch_deg", pitch_deg, "camera pitch below the horizon when no pose or metadata gives it (deg)");
    v("altitude_m", altitude_m, "camera altitude above the ground when unknown (m)");
    v("fov_deg", fov_deg, "horizontal field of view when the camera is unknown (deg)");
    v("extent_factor", extent_factor, "ground side covered: this factor x the width seen at the image centre");
    v("size_px", size_px, "orthorectified image size before finishing (px)");
  }
  void validate() const {
    require(pitch_deg > 5 && pitch_deg <= 90, "pitch_deg", "must lie in (5, 90]");
    require(altitude_m > 0, "altitude_m", "must be > 0, got {}", altitude_m);
    require(fov_deg > 1 && fov_deg < 170, "fov_deg", "must lie in (1, 170), got {}", fov_deg);
    require(size_px >= 16, "size_px", "must be >= 16");
    require(extent_factor > 0, "extent_factor", "must be > 0, got {}", extent_factor);
  }
};

struct ViewMeta {
  double pitch_deg = 45, altitude_m = 150, fov_deg = 60;
  double yaw_deg = 0;  // azimuth of the forward direction, counter-clockwise from east
  bool has_yaw = false;
  std::string source = "config";  // pose, metadata or config
};

// From a known pose (world z up, ground at z = ground_z).
ViewMeta meta_from_pose(const colmap::Camera& cam, const colmap::Image& pose, double ground_z);
// From <image>.json when present, else the config defaults.
ViewMeta meta_from_sidecar(const std::string& image, const FallbackOptions& o);

// Index of the most nadir-looking view (largest pitch; the first on ties).
size_t most_nadir(const std::vector<ViewMeta>& metas);

struct Orthorectified {
  cv::Mat image;  // BGR
  cv::Mat holes;  // 255 where the ground point falls outside the image
  double gsd_m = 0;
};

Orthorectified orthorectify(const cv::Mat& image, const ViewMeta& m, const FallbackOptions& o);

}  // namespace dul
