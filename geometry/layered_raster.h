// Orthographic rendering of a coloured cloud in plane coordinates (u, v, h), in two layers:
//
//   roof:   per pixel the local maximum height h_max (the highest point within the splat
//           radius); only points in [h_max - roof_band, h_max] are fused, weighted by
//           exp((h - h_max) / tau), with small Gaussian disc splats. The accumulated weight is the
//           roof occupancy alpha (capped at 1); pixels hit by fewer than min_hits points are cleared.
//           This keeps roof tops and drops facade points that project under a roof edge.
//   ground: the average colour of the points within [-ground_band, +ground_band] of the plane,
//           with the same splats.
//
// composite = alpha * roof + (1 - alpha) * ground; pixels reached by neither layer are holes.
// The grid is supersampled by `supersample`, holes are filled coarsely (push-pull) so that the
// Lanczos downsampling does not bleed black into their borders, and the hole mask is kept for
// the inpainting that follows.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/config/fields.h"

namespace dul {

// Defaults: the paper gives none. Lengths are scene metres (reconstructions are scaled to
// metres first, see geometry/ortho_pipeline.h).
struct RasterOptions {
  double roof_band_m = 1.0;          // Delta: a roof's own relief (parapets, gables) stays within it
  double tau_m = 0.0;                // 0: Delta / 2, as the method suggests
  double splat_radius_px = 2.0;      // Gaussian disc radius on the supersampled grid
  int min_hits = 2;                  // fewer points on a roof pixel: noise, cleared
  double ground_band_m = 0.12;       // b: a narrow band around the fitted plane (metres)
  double points_per_pixel = 4.0;     // rho: ground points wanted per output pixel
  double min_resolution_m = 0.05;    // r_min: finer than any UAV reconstruction we meet
  double max_resolution_m = 4.0;     // r_max: coarser would lose building outlines
  int64_t max_pixels = 2048 * 2048;  // P_max: bound on H x W of the output grid
  int supersample = 2;               // s: splat on an s-times finer grid, then Lanczos down

  template <class V>
  void visit(V& v) {
    v("roof_band_m", roof_band_m, "Delta: fuse points within this height below the local maximum (m)");
    v("tau_m", tau_m, "tau of the exponential height weights (m); 0 uses Delta / 2");
    v("splat_radius_px", splat_radius_px, "Gaussian splat radius on the supersampled grid (px)");
    v("min_hits", min_hits, "roof pixels hit by fewer points are cleared");
    v("ground_band_m", ground_band_m, "b: ground layer band around the plane, in metres (+/- b)");
    v("points_per_pixel", points_per_pixel, "rho: ground points per output pixel when choosing the resolution");
    v("min_resolution_m", min_resolution_m, "r_min: finest ground sampling distance (m/px)");
    v("max_resolution_m", max_resolution_m, "r_max: coarsest ground sampling distance (m/px)");
    v("max_pixels", max_pixels, "P_max: bound on the output grid's H x W");
    v("supersample", supersample, "s: supersampling factor of the splatting grid");
  }
  void validate() const;
  double tau() const { return tau_m > 0 ? tau_m : roof_band_m / 2; }
};

struct ResolutionEstimate {
  double area_m2 = 0;         // A: ground coverage
  int64_t ground_points = 0;  // N: points in the ground band
  double r_formula = 0;       // sqrt(A / (N / rho))
  double r = 0;               // after clipping
  bool clipped_min = false, clipped_max = false, clipped_pixels = false;
};

// `uv_ground`: plane coordinates of the ground-band points; extent in metres of the output.
ResolutionEstimate estimate_resolution(const std::vector<Eigen::Vector2f>& uv_ground, double extent_u, double extent_v,
                                       const RasterOptions& o);

struct OrthoGrid {
  double center_u = 0, center_v = 0;
  double res_m = 1;  // output pixel size
  int width = 0, height = 0;
  int supersample = 1;
  double fine_res() const { return res_m / supersample; }
  int fine_width() const { return width * supersample; }
  int fine_height() const { return height * supersample; }
  double u_min() const { return center_u - 0.5 * width * res_m; }
  double v_max() const { return center_v + 0.5 * height * res_m; }
};

OrthoGrid make_grid(double center_u, double center_v, double extent_u, double extent_v, double res_m, int supersample);

struct LayerImages {
  cv::Mat roof, roof_alpha, ground,
      ground_weight;  // fine grid, CV_32FC3 / CV_32F (colours BGR 0..255); keep_layers only
  cv::Mat image;      // output grid, CV_8UC3 BGR (holes coarsely filled)
  cv::Mat holes;      // output grid, CV_8U, 255 where no layer reached
  int64_t roof_points = 0, ground_points = 0, dropped_points = 0;
  double hole_fraction = 0;
};

// uvh: plane coordinates per point; rgb: colours (RGB order). The fine grid's layers (roof,
// roof_alpha, ground, ground_weight) are kept only with `keep_layers` (renders with debug
// output): the rows are otherwise processed in bands, and nothing of the fine grid but the
// composite is held whole.
LayerImages rasterize_layers(const std::vector<Eigen::Vector3f>& uvh, const std::vector<std::array<uint8_t, 3>>& rgb,
                             const OrthoGrid& grid, const RasterOptions& o, bool keep_layers = false);

// Fills `img` (CV_32FC3) where `valid` is 0 from coarser levels of a weighted pyramid.
void push_pull_fill(cv::Mat& img, const cv::Mat& valid);

inline void RasterOptions::validate() const {
  require(roof_band_m > 0, "roof_band_m", "must be > 0");
  require(tau_m >= 0, "tau_m", "must be >= 0 (0: Delta / 2), got {}", tau_m);
  require(splat_radius_px >= 0.5 && splat_radius_px <= 16, "splat_radius_px", "must lie in [0.5, 16]");
  require(min_hits >= 1, "min_hits", "must be >= 1");
  require(ground_band_m > 0, "ground_band_m", "must be > 0");
  require(points_per_pixel > 0, "points_per_pixel", "must be > 0");
  require(min_resolution_m > 0 && max_resolution_m >= min_resolution_m, "max_resolution_m",
          "needs 0 < min_resolution_m <= max_resolution_m");
  require(max_pixels >= 64, "max_pixels", "must be >= 64");
  require(supersample >= 1 && supersample <= 8, "supersample", "must lie in [1, 8]");
}

}  // namespace dul
