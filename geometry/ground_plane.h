// The ground plane of a reconstruction: a RANSAC plane fit (PCL) on the lower part of the
// cloud, an orthonormal basis {u, v, n} with n pointing up, and plane coordinates (u, v, h).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/config/fields.h"
#include "core/formats/ply.h"

namespace dul {

// Which side of the plane is up: the cameras' (they fly above the ground), or the heights' (the
// cloud's mass above the plane: Eq. 2's "if the height distribution indicates a downward
// normal, we flip it"). Without cameras both read the heights.
enum class PlaneUp { Cameras, Heights };
inline const EnumTable<PlaneUp>& enum_table(PlaneUp) {
  static const EnumTable<PlaneUp> t = {{"cameras", PlaneUp::Cameras}, {"heights", PlaneUp::Heights}};
  return t;
}

enum class PlaneAxes { WorldX, FirstCamera, Pca };
inline const EnumTable<PlaneAxes>& enum_table(PlaneAxes) {
  static const EnumTable<PlaneAxes> t = {
      {"world_x", PlaneAxes::WorldX}, {"first_camera", PlaneAxes::FirstCamera}, {"pca", PlaneAxes::Pca}};
  return t;
}

struct PlaneFitOptions {
  double distance_threshold_m = 0.3;  // RANSAC inlier distance
  int max_iterations = 2000;
  // RANSAC scores each hypothesis on every point it is given, so it runs on this many points drawn
  // from the lower part (0: all of them), and the plane it finds is refined by least squares on
  // all of them (bench/raster_bench: 500 k points).
  int sample_points = 20000;
  double lower_fraction = 0.5;         // fit on this lowest fraction of the points (along a first up guess)
  double min_inlier_fraction = 0.05;   // of the fitted points; below it the fit "does not hold"
  PlaneAxes axes = PlaneAxes::WorldX;  // in-plane orientation of u (v = n x u)
  PlaneUp up_from = PlaneUp::Cameras;  // which side is up (the first guess and the final sign)

  template <class V>
  void visit(V& v) {
    v("distance_threshold_m", distance_threshold_m, "RANSAC inlier distance (scene metres)");
    v("max_iterations", max_iterations, "RANSAC iterations");
    v("sample_points", sample_points,
      "RANSAC runs on this many points drawn from the lower part (0: all); the plane is then refined on all of them");
    v("lower_fraction", lower_fraction, "fit on this lowest fraction of the cloud along a first guess of up");
    v("min_inlier_fraction", min_inlier_fraction, "fewer inliers (as a fraction of the fitted points) fail the fit");
    v("up_from", up_from,
      "which side of the plane is up: cameras (they lie above it) or heights (the cloud's mass, as the paper)");
    v("axes", axes, "u axis: world_x (projected world x; north-up for geo-aligned frames), first_camera or pca");
  }
  void validate() const {
    require(distance_threshold_m > 0, "distance_threshold_m", "must be > 0");
    require(max_iterations > 0, "max_iterations", "must be > 0");
    require(sample_points == 0 || sample_points >= 3, "sample_points", "must be 0 (all) or >= 3, got {}",
            sample_points);
    require(lower_fraction > 0 && lower_fraction <= 1, "lower_fraction", "must lie in (0, 1]");
    require(min_inlier_fraction >= 0 && min_inlier_fraction <= 1, "min_inlier_fraction", "must lie in [0, 1], got {}",
            min_inlier_fraction);
  }
};

struct GroundPlane {
  Eigen::Vector3d normal{0, 0, 1}, u{1, 0, 0}, v{0, 1, 0};
  Eigen::Vector3d origin{0, 0, 0};  // centroid of the inliers
  size_t fitted = 0, inliers = 0;
  double rmse = 0;
  bool flipped = false;  // the fitted normal pointed down and was flipped
  bool holds = false;    // enough inliers

  Eigen::Vector3d to_plane(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - origin;
    return {d.dot(u), d.dot(v), d.dot(normal)};
  }
  Eigen::Vector3d from_plane(double pu, double pv, double h) const { return origin + pu * u + pv * v + h * normal; }
};

// `cameras`: camera centres (empty when unknown), which decide "up" when given; else the
// heights' skew does (buildings and trees stand above the ground, not below it).
// `first_camera_right`: the first camera's x axis, for PlaneAxes::FirstCamera.
GroundPlane fit_ground_plane(const PointCloud& cloud, const PlaneFitOptions& opts,
                             const std::vector<Eigen::Vector3d>& cameras,
                             const Eigen::Vector3d& first_camera_right = Eigen::Vector3d(1, 0, 0));

}  // namespace dul
