// Rendering the synthetic world by height-field ray casting: oblique perspective drone views
// (colour, depth, labels) and the nadir orthographic satellite image, with sun shading and cast
// shadows; and the scene's coloured point cloud. All colours go through one shading function,
// so the cloud, the drone views and the satellite image agree when lit alike.
#pragma once

#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

#include "core/config/fields.h"
#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "datasets/synthetic/scene.h"

namespace dul::synth {

struct Light {
  double azimuth_deg = 135;  // direction the sun shines from, counter-clockwise from +x (east)
  double elevation_deg = 50;
  double intensity = 1.0;
  double ambient = 0.38;
  template <class V>
  void visit(V& v) {
    v("azimuth_deg", azimuth_deg, "sun azimuth, counter-clockwise from east (deg)");
    v("elevation_deg", elevation_deg, "sun elevation above the horizon (deg)");
    v("intensity", intensity, "direct light intensity");
    v("ambient", ambient, "ambient light level");
  }
  void validate() const {
    require(elevation_deg > 5 && elevation_deg <= 90, "elevation_deg", "must lie in (5, 90], got {}", elevation_deg);
  }
  cv::Vec3f direction() const;  // unit vector towards the sun
};

// How the satellite image differs from the drone views (the cross-view domain gap).
struct Appearance {
  double season = 0.0;      // 0: the drone's season; 1: autumn vegetation
  double blur_px = 0.0;     // Gaussian blur sigma on the satellite image
  double noise = 0.0;       // sensor noise sigma (in 8-bit levels)
  double saturation = 1.0;  // colour saturation factor
  double brightness = 1.0;
  template <class V>
  void visit(V& v) {
    v("season", season, "0 keeps the drone's season; 1 turns vegetation to autumn colours");
    v("blur_px", blur_px, "Gaussian blur sigma of the satellite image (px)");
    v("noise", noise, "sensor noise sigma of the satellite image (8-bit levels)");
    v("saturation", saturation, "saturation factor of the satellite image");
    v("brightness", brightness, "brightness factor of the satellite image");
  }
  void validate() const {
    require(season >= 0 && season <= 1, "season", "must lie in [0, 1]");
    require(blur_px >= 0 && noise >= 0, "blur_px", "blur and noise must be >= 0");
  }
};

struct PinholeCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 9> R{};  // world to camera, rows: right, down, forward
  std::array<double, 3> C{};  // centre in world coordinates

  static PinholeCamera look_at(const cv::Vec3d& eye, const cv::Vec3d& target, double fov_deg, int width, int height);
  colmap::Camera colmap_camera(uint32_t id) const;
  colmap::Image colmap_image(uint32_t id, uint32_t camera_id, const std::string& name) const;
};

// Per cell: 1 when the top surface sees the sun.
std::vector<uint8_t> compute_shadows(const Scene& scene, const Light& light);

// Linear albedo lit by the sun -> 8-bit sRGB-like colour (RGB order).
cv::Vec3f shade(const cv::Vec3f& albedo, const cv::Vec3f& normal, bool lit, const Light& light);
cv::Vec3b encode(const cv::Vec3f& linear_rgb);

struct ViewRender {
  cv::Mat color;  // CV_8UC3, BGR
  cv::Mat depth;  // CV_32F, metres along the optical axis; 0 where the ray sees the sky
  cv::Mat label;  // CV_8U, Label values
};

// `supersample` x `supersample` rays per pixel for colour; depth and label from the centre ray.
ViewRender render_view(const Scene& scene, const std::vector<uint8_t>& lit, const Light& light,
                       const PinholeCamera& cam, int supersample);

// North-up nadir orthographic image of the square of side `extent_m` centred on the scene
// centre, `size` x `size` pixels (BGR), with the appearance shift applied.
cv::Mat render_satellite(const Scene& scene, const std::vector<uint8_t>& lit, const Light& light,
                         const Appearance& look, double extent_m, int size, int supersample, uint64_t seed);

// Tops of all cells plus vertical wall faces, every `spacing` metres, coloured by shade().
PointCloud scene_cloud(const Scene& scene, const std::vector<uint8_t>& lit, const Light& light, double spacing);

}  // namespace dul::synth
