// The layered rasteriser in row bands against the whole-grid reference, and at the edges.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/runtime/rng.h"
#include "geometry/layered_raster.h"
#include "tests/geometry/raster_reference_fixture.h"
#include "tests/test_util.h"

namespace dul {
namespace {

// The banded rasteriser gives what the whole-grid one it replaced gave, bit for bit, for any
// thread count: roofs of several heights (their walls and clutter), ground, holes, points in the
// margins past every edge, several splat radii and supersampling factors.
TEST(Raster, BandsMatchTheWholeGridReferenceBitForBit) {
  Rng rng(11);
  std::vector<Eigen::Vector3f> uvh;
  std::vector<std::array<uint8_t, 3>> rgb;
  for (int i = 0; i < 60000; ++i) {
    const float u = static_cast<float>(rng.uniform(-31, 31)), v = static_cast<float>(rng.uniform(-31, 31));
    if (std::abs(u + 12) < 5 && std::abs(v - 3) < 5) continue;  // a hole
    float h = static_cast<float>(rng.uniform(-0.08, 0.08));
    if (std::fmod(std::abs(u), 17.0f) < 7 && std::fmod(std::abs(v), 13.0f) < 6)
      h = 6 + static_cast<float>(std::floor(std::abs(u) / 17)) * 3 + static_cast<float>(rng.uniform(0, 0.8));
    if (i % 37 == 0) h = static_cast<float>(rng.uniform(-2, 20));  // walls, clutter, points below the ground
    uvh.emplace_back(u, v, h);
    rgb.push_back(
        {static_cast<uint8_t>(rng.next()), static_cast<uint8_t>(rng.next()), static_cast<uint8_t>(rng.next())});
  }
  auto same = [](const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() && std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
  };
  const int threads = cv::getNumThreads();
  for (const auto& [radius, supersample, res] :
       {std::tuple{2.0, 2, 0.25}, std::tuple{3.5, 1, 0.2}, std::tuple{0.7, 3, 0.5}}) {
    RasterOptions o;
    o.splat_radius_px = radius;
    o.supersample = supersample;
    const OrthoGrid grid = make_grid(0.3, -0.2, 60, 60, res, supersample);
    const LayerImages ref = test::reference_rasterize_layers(uvh, rgb, grid, o);
    for (int t : {1, 2, 3}) {
      cv::setNumThreads(t);
      const LayerImages L = rasterize_layers(uvh, rgb, grid, o, /*keep_layers=*/true);
      const std::string what = fmt::format("radius {}, supersample {}, {} threads", radius, supersample, t);
      EXPECT_TRUE(same(L.image, ref.image)) << what;
      EXPECT_TRUE(same(L.holes, ref.holes)) << what;
      EXPECT_TRUE(same(L.roof, ref.roof)) << what;
      EXPECT_TRUE(same(L.roof_alpha, ref.roof_alpha)) << what;
      EXPECT_TRUE(same(L.ground, ref.ground)) << what;
      EXPECT_TRUE(same(L.ground_weight, ref.ground_weight)) << what;
      EXPECT_EQ(L.roof_points, ref.roof_points) << what;
      EXPECT_EQ(L.ground_points, ref.ground_points) << what;
      EXPECT_EQ(L.dropped_points, ref.dropped_points) << what;
      EXPECT_EQ(L.hole_fraction, ref.hole_fraction) << what;
      EXPECT_GT(L.hole_fraction, 0.0) << what;  // the hole is there, and push-pull filled round it
      const LayerImages lean = rasterize_layers(uvh, rgb, grid, o);
      EXPECT_TRUE(same(lean.image, ref.image)) << what;
      EXPECT_TRUE(lean.roof.empty());  // the fine layers only on request
    }
    cv::setNumThreads(threads);
  }
}

// A roof point just past the image edge splats onto pixels whose local top height it never
// raised (nothing there); its roof weight must stay a weight (a wild table read crashed here).
TEST(Raster, RoofPointsPastTheEdgeSplatSafely) {
  std::vector<Eigen::Vector3f> uvh;
  std::vector<std::array<uint8_t, 3>> rgb;
  for (float v = -9.75f; v < 10; v += 0.5f) {
    uvh.emplace_back(-10.1f, v, 8.0f);  // beyond u_min by less than the splat radius
    rgb.push_back({200, 10, 10});
    uvh.emplace_back(0.0f, v, 0.0f);
    rgb.push_back({10, 200, 10});
  }
  RasterOptions o;
  o.splat_radius_px = 3;
  const OrthoGrid grid = make_grid(0, 0, 20, 20, 0.5, 2);
  const LayerImages L = rasterize_layers(uvh, rgb, grid, o, /*keep_layers=*/true);
  EXPECT_EQ(cv::countNonZero(L.roof_alpha != L.roof_alpha), 0);  // no NaN
  double lo = 0, hi = 0;
  cv::minMaxLoc(L.roof_alpha, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
}

}  // namespace
}  // namespace dul
