// Stage 1, the whole pseudo-satellite orthophoto pipeline:
//
//   geometry: a given cloud | known poses + depth maps (depth fusion) | COLMAP (dense when it
//             has CUDA, else depth fusion of the depth priors aligned to its sparse points, else
//             its sparse points)
//   -> ground plane (PCL RANSAC) -> metric scale -> plane coordinates
//   -> resolution from coverage -> layered rasterisation -> inpainting -> harmonisation
//   -> fixed centre crop -> output size
//
// Any failure on the way (COLMAP fails or registers too few views, too few points, a plane fit
// that does not hold, an orthophoto that would be mostly holes) takes the perspective fallback,
// and the sidecar says which path was taken and why.
//
// Scale: a COLMAP model's units are arbitrary, so it is scaled to metres by assuming the median
// camera height above the fitted ground is `assumed_altitude_m`; clouds from known poses with
// metric depth (the synthetic world) are metric already.
#pragma once

#include <array>
#include <string>

#include "core/config/fields.h"
#include "geometry/colmap_runner.h"
#include "geometry/depth_fusion.h"
#include "geometry/finishing.h"
#include "geometry/ground_plane.h"
#include "geometry/layered_raster.h"
#include "geometry/perspective_fallback.h"
#include "geometry/renderer.h"

namespace dul {

// bbox: the cloud's bounding box in plane coordinates frames the orthophoto, x from u_min and y
// from v_min (Eq. 3); extent_m does not apply. The others centre a square of extent_m.
enum class CenterMode { Auto, LookAt, Cloud, Point, Bbox };
inline const EnumTable<CenterMode>& enum_table(CenterMode) {
  static const EnumTable<CenterMode> t = {{"auto", CenterMode::Auto},
                                          {"look_at", CenterMode::LookAt},
                                          {"cloud", CenterMode::Cloud},
                                          {"point", CenterMode::Point},
                                          {"bbox", CenterMode::Bbox}};
  return t;
}

struct OrthoOptions {
  ColmapOptions colmap;
  DepthFusionOptions fusion;
  PlaneFitOptions plane;
  RasterOptions raster;
  FinishOptions finish;
  FallbackOptions fallback;
  double assumed_altitude_m = 150;  // COLMAP models: median camera height above ground, for the scale
  bool cloud_is_metric = false;     // a given PLY: already in metres
  CenterMode center = CenterMode::Auto;
  std::array<double, 3> center_point{0, 0, 0};  // world point for center: point
  double extent_m = 0;                          // side of the rendered square; 0: from the cameras (or the ground)
  double orbit_extent_factor = 0.75;            // extent 0 with cameras: 2 x factor x their median ground distance
  bool densify_sparse = true;                   // COLMAP without dense stereo or priors: interpolate sparse depths
  int densify_max_gap_px = 32;
  bool adaptive_splats = true;      // widen splats when r_max clips a sparse cloud's resolution
  double ground_band_sigmas = 2.0;  // widen b to this many robust sigma of the ground's heights (0: b as given)
  int min_cloud_points = 200;
  double max_hole_fraction = 0.85;  // more holes than the cloud leaves: take the fallback
  // Holes the cloud leaves take the ground plane's colour as the steepest view sees it, before
  // inpainting (geometry/ground_fill.h); views lower than the elevation fill nothing.
  bool ground_fill = true;
  double ground_fill_min_elevation_deg = 20;
  // A flight that records its heading: turn the plane axes so that the cameras' forward
  // directions meet their recorded yaw (<image>.json `yaw_deg`, counter-clockwise from east):
  // the orthophoto comes out north-up up to the compass's error. Fewer than 2 logged views: the
  // model's own axes, noted in the sidecar.
  bool heading_from_flight_log = false;
  bool use_fallback = true;  // false: fail instead
  // One prompt for each UAV image (the paper's "for each oblique UAV image"): the place's
  // reconstruction rendered over that image's ground footprint, centred where its optical axis
  // meets the ground plane, of side 2 x orbit_extent_factor x its ground distance (extent_m when
  // set), at the place's resolution. On the fallback path, each image's own rectification.
  bool per_image = false;

  template <class V>
  void visit(V& v) {
    v("colmap", colmap, "reconstruction with COLMAP");
    v("fusion", fusion, "depth fusion of per-view depth maps into a dense cloud");
    v("plane", plane, "RANSAC ground plane");
    v("raster", raster, "resolution and layered rasterisation");
    v("finish", finish, "inpainting, harmonisation, centre crop, output size");
    v("fallback", fallback, "perspective orthorectification when reconstruction fails");
    v("assumed_altitude_m", assumed_altitude_m,
      "COLMAP models are scaled so that the median camera height is this (m)");
    v("cloud_is_metric", cloud_is_metric, "a given PLY is in metres (else scaled like a COLMAP model)");
    v("center", center,
      "centre of the orthophoto: auto (look_at with cameras, else cloud), look_at, cloud, point, or bbox (the cloud's "
      "bounding box frames it, as the paper's Eq. 3)");
    v("center_point", center_point, "world point for center: point");
    v("extent_m", extent_m, "side of the rendered square (m); 0: from the cameras' orbit, else the ground's spread");
    v("orbit_extent_factor", orbit_extent_factor,
      "extent_m 0 with cameras: 2 x this x the cameras' median ground distance");
    v("densify_sparse", densify_sparse,
      "without dense stereo or depth priors: interpolate each view's sparse SfM depths and fuse them");
    v("densify_max_gap_px", densify_max_gap_px, "largest image gap the sparse-depth interpolation bridges (px)");
    v("adaptive_splats", adaptive_splats, "widen the splats by r_formula / r when r_max clips the resolution");
    v("ground_band_sigmas", ground_band_sigmas,
      "widen the ground band b to this many robust sigma (1.4826 MAD) of the heights near the plane when larger; 0 "
      "keeps b (the paper's fixed band)");
    v("min_cloud_points", min_cloud_points, "smaller clouds take the fallback");
    v("max_hole_fraction", max_hole_fraction, "an orthophoto whose cloud leaves more holes takes the fallback");
    v("ground_fill", ground_fill,
      "fill the cloud's holes with the ground plane as the steepest registered view sees it, before inpainting");
    v("ground_fill_min_elevation_deg", ground_fill_min_elevation_deg,
      "ground_fill: views seeing a point lower than this fill nothing there");
    v("heading_from_flight_log", heading_from_flight_log,
      "turn the orthophoto north-up from the flight logs' recorded yaw (<image>.json yaw_deg) where they exist");
    v("use_fallback", use_fallback, "take the perspective fallback on failure (else fail)");
    v("per_image", per_image,
      "also render one prompt per UAV image: the place's reconstruction over that image's footprint (the fallback: its "
      "own rectification)");
  }
  void validate() const {
    require(assumed_altitude_m > 0, "assumed_altitude_m", "must be > 0");
    require(extent_m >= 0, "extent_m", "must be >= 0");
    require(orbit_extent_factor > 0, "orbit_extent_factor", "must be > 0, got {}", orbit_extent_factor);
    require(ground_band_sigmas >= 0 && ground_band_sigmas <= 10, "ground_band_sigmas", "must lie in [0, 10], got {}",
            ground_band_sigmas);
    require(densify_max_gap_px >= 0, "densify_max_gap_px", "must be >= 0, got {}", densify_max_gap_px);
    require(min_cloud_points >= 0, "min_cloud_points", "must be >= 0, got {}", min_cloud_points);
    require(max_hole_fraction > 0 && max_hole_fraction <= 1, "max_hole_fraction", "must lie in (0, 1]");
    require(ground_fill_min_elevation_deg >= 0 && ground_fill_min_elevation_deg < 90, "ground_fill_min_elevation_deg",
            "must lie in [0, 90), got {}", ground_fill_min_elevation_deg);
  }
};

RenderResult render_ortho(const RenderInput& in, const OrthoOptions& o);

struct PerspectiveOptions {
  FallbackOptions fallback;
  FinishOptions finish;
  template <class V>
  void visit(V& v) {
    v("fallback", fallback, "orthorectification settings");
    v("finish", finish, "inpainting, harmonisation, centre crop, output size");
  }
};

// The fallback alone; `reason` is recorded in the sidecar.
RenderResult render_perspective(const RenderInput& in, const FallbackOptions& fb, const FinishOptions& fin,
                                const std::string& reason);

}  // namespace dul
