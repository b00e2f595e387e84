#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <tuple>

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/loader.h"
#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "core/io/image_io.h"
#include "core/runtime/rng.h"
#include "datasets/synthetic/render.h"
#include "datasets/synthetic/world.h"
#include "geometry/depth_fusion.h"
#include "geometry/ground_plane.h"
#include "geometry/layered_raster.h"
#include "geometry/ortho_pipeline.h"
#include "geometry/perspective_fallback.h"
#include "tests/geometry/raster_reference_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

double psnr(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat fa, fb;
  a.convertTo(fa, CV_64FC3);
  b.convertTo(fb, CV_64FC3);
  cv::Mat d = fa - fb;
  const cv::Scalar m = cv::mean(d.mul(d));
  const double mse = (m[0] + m[1] + m[2]) / 3;
  return 10 * std::log10(255.0 * 255.0 / mse);
}

synth::SynthOptions tiny_world() {
  auto o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  o.train_places = 1;
  o.test_places = 1;
  o.distractor_places = 0;
  return o;
}

// The orthophoto of a scene's ground-truth cloud reproduces the generator's nadir satellite
// render: same footprint, same crop, PSNR >= 25 dB.
TEST(Stage1, OrthoOfTheTruthCloudMatchesTheSatellite) {
  test::TempDir d;
  auto w = tiny_world();
  synth::write_world(w, d.path());
  const std::string id = synth::world_ids(w).train[0];
  const fs::path r(d.path());
  OrthoOptions o;
  o.cloud_is_metric = true;
  o.center = CenterMode::Point;
  const double c = w.scene.extent_m / 2;
  o.center_point = {c, c, 0};
  o.extent_m = w.satellite_extent_m;
  o.finish.output_size = w.satellite_size;
  o.finish.harmonize = HarmonizeMethod::None;
  RenderInput in;
  in.images = {(r / "train/drone" / id / "image-01.jpeg").string()};
  in.cloud_path = (r / "synthetic" / id / "cloud.ply").string();
  RenderResult res = render_ortho(in, o);
  EXPECT_EQ(res.sidecar["path"], "ortho_layered");
  const cv::Mat sat = read_image((r / "train/satellite" / id / (id + ".jpg")).string(), cv::IMREAD_COLOR);
  const cv::Mat expected = resize_to(center_crop(sat, o.finish.crop_fraction), w.satellite_size);
  const double p = psnr(res.image, expected);
  EXPECT_GE(p, 25.0) << "PSNR " << p;
}

PointCloud tilted_scene(const Eigen::Vector3d& n, uint64_t seed, double sign = 1) {
  // Ground on a tilted plane with noise, boxes above it, and some outliers.
  Rng rng(seed);
  const Eigen::Vector3d nn = n.normalized();
  const Eigen::Vector3d a = nn.unitOrthogonal(), b = nn.cross(a);
  PointCloud c;
  for (int k = 0; k < 20000; ++k) {
    const double u = rng.uniform(-50, 50), v = rng.uniform(-50, 50);
    double h = rng.uniform(-0.05, 0.05);
    if (std::abs(u - 10) < 8 && std::abs(v + 5) < 8) h = 15 + rng.uniform(-0.1, 0.1);  // a roof
    if (k % 50 == 0) h = rng.uniform(0, 30);                                           // clutter
    const Eigen::Vector3d p = u * a + v * b + sign * h * nn + Eigen::Vector3d(3, -2, 7);
    c.add(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]), 100, 100, 100);
  }
  return c;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

TEST(Stage1, PlaneFitRecoversATiltedNormalAndPointsUp) {
  const Eigen::Vector3d n(0.2, -0.35, 0.9);
  PlaneFitOptions o;
  o.distance_threshold_m = 0.2;
  GroundPlane g = fit_ground_plane(tilted_scene(n, 1), o, {});
  ASSERT_TRUE(g.holds);
  EXPECT_LT(angle_deg(g.normal, n), 1.0);  // up: the roofs and clutter stand on its positive side
  EXPECT_NEAR(g.u.dot(g.normal), 0, 1e-9);
  EXPECT_NEAR(g.v.dot(g.normal.cross(g.u)), 1, 1e-9);
  // The same scene upside down: the normal follows the mass, whatever sign RANSAC returned.
  GroundPlane down = fit_ground_plane(tilted_scene(n, 1, -1), o, {});
  EXPECT_LT(angle_deg(down.normal, -n), 1.0);
  // Cameras decide when given: below the plane here, so "up" points at them.
  const Eigen::Vector3d cam = Eigen::Vector3d(3, -2, 7) - 100 * n.normalized();
  GroundPlane by_cam = fit_ground_plane(tilted_scene(n, 1), o, {cam});
  EXPECT_LT(angle_deg(by_cam.normal, -n), 1.0);
  EXPECT_TRUE(g.flipped != fit_ground_plane(tilted_scene(n, 1), o, {cam}).flipped);
  // up_from: heights (the paper's rule after Eq. 2) ignores the cameras: the mass decides.
  PlaneFitOptions heights = o;
  heights.up_from = PlaneUp::Heights;
  EXPECT_LT(angle_deg(fit_ground_plane(tilted_scene(n, 1), heights, {cam}).normal, n), 1.0);
}

// center: bbox frames the orthophoto on the cloud's bounding box (Eq. 3): its grid spans the
// box's sides from (u_min, v_min), where the default look-at square spans the cameras' orbit.
TEST(Stage1, BboxCenterFramesTheCloudsBoundingBox) {
  test::TempDir d;
  // A flat 60 x 30 m ground in metres, plane z = 0.
  PointCloud c;
  Rng rng(3);
  for (int k = 0; k < 40000; ++k)
    c.add(static_cast<float>(rng.uniform(0, 60)), static_cast<float>(rng.uniform(0, 30)),
          static_cast<float>(rng.uniform(-0.02, 0.02)), static_cast<uint8_t>(rng.uniform(0, 255)), 120, 80);
  const std::string ply = (fs::path(d.path()) / "c.ply").string();
  write_ply(ply, c);
  OrthoOptions o;
  o.cloud_is_metric = true;
  o.center = CenterMode::Bbox;
  o.extent_m = 5;  // does not apply to bbox
  o.finish.harmonize = HarmonizeMethod::None;
  o.finish.crop_fraction = 0;
  RenderInput in;
  in.cloud_path = ply;
  const RenderResult r = render_ortho(in, o);
  ASSERT_EQ(r.sidecar["path"], "ortho_layered") << r.sidecar.dump();
  const double res = r.sidecar["resolution"]["r_m"].get<double>();
  const double h = r.sidecar["size"][0].get<double>(), w = r.sidecar["size"][1].get<double>();
  EXPECT_NEAR(w * res, 60.0, 2 * res) << r.sidecar.dump();
  EXPECT_NEAR(h * res, 30.0, 2 * res) << r.sidecar.dump();
}

// RANSAC on a sample refined on all the points finds the plane that RANSAC on all of them finds,
// and counts its inliers over all of them.
TEST(Stage1, PlaneFitOnASampleRefinedOnAllPoints) {
  const Eigen::Vector3d n(-0.1, 0.25, 0.95);
  PlaneFitOptions all;
  all.distance_threshold_m = 0.2;
  all.sample_points = 0;
  PlaneFitOptions sampled = all;
  sampled.sample_points = 500;  // of the ~10,000 lower points
  const PointCloud scene = tilted_scene(n, 3);
  const GroundPlane a = fit_ground_plane(scene, all, {}), s = fit_ground_plane(scene, sampled, {});
  ASSERT_TRUE(a.holds);
  ASSERT_TRUE(s.holds);
  EXPECT_LT(angle_deg(s.normal, a.normal), 0.05);
  EXPECT_LT(angle_deg(s.normal, n), 0.5);
  EXPECT_NEAR(static_cast<double>(s.inliers), static_cast<double>(a.inliers), 0.01 * static_cast<double>(a.inliers));
  EXPECT_EQ(s.fitted, a.fitted);
  EXPECT_GT(s.inliers, 500u);  // counted over all the lower points, not the sample
  EXPECT_NEAR((s.origin - a.origin).dot(n.normalized()), 0, 0.01);
  PlaneFitOptions bad = all;
  bad.sample_points = 2;
  EXPECT_THROW(bad.validate(), Error);
}

TEST(Stage1, ResolutionIsClippedAndBoundedByPMax) {
  RasterOptions o;
  o.points_per_pixel = 4;
  o.min_resolution_m = 0.5;
  o.max_resolution_m = 2.0;
  o.max_pixels = 10000;
  std::vector<Eigen::Vector2f> dense, sparse;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) dense.emplace_back(i * 0.1f, j * 0.1f);  // 100 points per m^2
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) sparse.emplace_back(i * 5.0f, j * 5.0f);  // one per 25 m^2
  ResolutionEstimate e = estimate_resolution(dense, 20, 20, o);
  EXPECT_NEAR(e.r_formula, 0.2, 0.03);  // sqrt(A / (N / rho)) = sqrt(400 / 10000)
  EXPECT_TRUE(e.clipped_min);
  EXPECT_DOUBLE_EQ(e.r, 0.5);
  e = estimate_resolution(sparse, 100, 100, o);
  EXPECT_TRUE(e.clipped_max);
  EXPECT_DOUBLE_EQ(e.r, 2.0);
  e = estimate_resolution(dense, 1000, 1000, o);  // 0.5 m over 1 km would exceed P_max
  EXPECT_TRUE(e.clipped_pixels);
  const OrthoGrid g = make_grid(0, 0, 1000, 1000, e.r, 2);
  EXPECT_LE(static_cast<int64_t>(g.width) * g.height, o.max_pixels);
}

TEST(Stage1, RoofAndGroundLayersComposite) {
  // Green ground, a red roof at 10 m on a 10 x 10 m square, blue wall points under its edges.
  std::vector<Eigen::Vector3f> uvh;
  std::vector<std::array<uint8_t, 3>> rgb;
  for (float u = -20; u <= 20; u += 0.25f)
    for (float v = -20; v <= 20; v += 0.25f) {
      const bool under_roof = std::abs(u) < 5 && std::abs(v) < 5;
      if (!under_roof) {
        uvh.emplace_back(u, v, 0.0f);
        rgb.push_back({0, 200, 0});
      } else {
        uvh.emplace_back(u, v, 10.0f + 0.1f * std::sin(u));
        rgb.push_back({220, 0, 0});
      }
      if (under_roof && (std::abs(u) > 4.7f || std::abs(v) > 4.7f))
        for (float h = 0.5f; h < 9.5f; h += 0.5f) {
          uvh.emplace_back(u, v, h);
          rgb.push_back({0, 0, 255});
        }
    }
  RasterOptions o;
  const OrthoGrid grid = make_grid(0, 0, 40, 40, 0.5, 2);
  LayerImages L = rasterize_layers(uvh, rgb, grid, o, /*keep_layers=*/true);
  auto at = [&](double u, double v) {
    const int x = static_cast<int>((u - grid.u_min()) / grid.res_m),
              y = static_cast<int>((grid.v_max() - v) / grid.res_m);
    return L.image.at<cv::Vec3b>(y, x);
  };
  const cv::Vec3b roof = at(0, 0), ground = at(12, 12), edge = at(4.8, 0);
  EXPECT_GT(roof[2], 200);  // BGR: red roof
  EXPECT_LT(roof[0], 20);
  EXPECT_GT(ground[1], 180);  // green ground
  EXPECT_LT(edge[0], 40);     // the walls under the roof edge do not show
  EXPECT_GT(edge[2], 150);
  EXPECT_LT(L.hole_fraction, 0.01);
  EXPECT_GT(L.roof_alpha.at<float>(grid.fine_height() / 2, grid.fine_width() / 2), 0.99f);
  EXPECT_LT(L.roof_alpha.at<float>(5, 5), 0.01f);
}

TEST(Stage1, ScaleAndShiftFitIsRobust) {
  Rng rng(3);
  std::vector<double> x, y;
  for (int i = 0; i < 400; ++i) {
    const double d = rng.uniform(0.1, 1.0);
    x.push_back(d);
    y.push_back(i % 5 == 0 ? rng.uniform(0.1, 10) : 2.5 * d - 0.07);  // 20% outliers
  }
  DepthFusionOptions o;
  const ScaleShift f = fit_scale_shift(x, y, o, 1);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.scale, 2.5, 1e-3);
  EXPECT_NEAR(f.shift, -0.07, 1e-3);
  EXPECT_GE(f.inliers, 320);
}

// A flat textured ground seen by one oblique camera: orthorectifying through the ground-plane
// homography of its pose gives back the texture.
TEST(Stage1, PerspectiveFallbackRectifiesAFlatGround) {
  synth::Scene sc;
  sc.n = 800;
  sc.cell = 0.25;
  sc.extent = 200;
  sc.height.assign(static_cast<size_t>(sc.n) * sc.n, 0.0f);
  sc.label.assign(sc.height.size(), synth::kGround);
  sc.normal.assign(sc.height.size(), cv::Vec3f(0, 0, 1));
  sc.owner.assign(sc.height.size(), -1);
  sc.albedo.resize(sc.height.size());
  auto texture = [](double x, double y) {
    const float a = synth::fbm(x / 6, y / 6, 5, 3), b = synth::fbm(x / 9, y / 9, 7, 2);
    return cv::Vec3f(0.2f + 0.6f * a, 0.2f + 0.5f * b, 0.3f + 0.4f * a * b);
  };
  for (int j = 0; j < sc.n; ++j)
    for (int i = 0; i < sc.n; ++i) sc.albedo[sc.idx(i, j)] = texture((i + 0.5) * sc.cell, (j + 0.5) * sc.cell);
  sc.max_height = 0;
  synth::Light light;
  const std::vector<uint8_t> lit(sc.height.size(), 1);
  const cv::Vec3d target(100, 100, 0), eye(100 - 60 * std::cos(0.7), 100 - 60 * std::sin(0.7), 70);
  const auto cam = synth::PinholeCamera::look_at(eye, target, 50, 256, 256);
  const synth::ViewRender view = synth::render_view(sc, lit, light, cam, 2);
  const ViewMeta meta = meta_from_pose(cam.colmap_camera(1), cam.colmap_image(1, 1, "v.jpg"), 0.0);
  EXPECT_NEAR(meta.altitude_m, 70, 1e-9);
  FallbackOptions fo;
  fo.size_px = 128;
  fo.extent_factor = 0.5;
  const Orthorectified o = orthorectify(view.color, meta, fo);
  // The expected ortho: the texture around the optical axis's ground point, north up.
  cv::Mat expected(o.image.size(), CV_8UC3);
  const double dist = std::hypot(target[0] - eye[0], target[1] - eye[1]);
  const double cx = eye[0] + (target[0] - eye[0]) / dist * (70 / std::tan(meta.pitch_deg * M_PI / 180)),
               cy = eye[1] + (target[1] - eye[1]) / dist * (70 / std::tan(meta.pitch_deg * M_PI / 180));
  for (int r = 0; r < expected.rows; ++r)
    for (int c = 0; c < expected.cols; ++c) {
      const double x = cx + (c + 0.5 - expected.cols / 2.0) * o.gsd_m,
                   y = cy + (expected.rows / 2.0 - r - 0.5) * o.gsd_m;
      const cv::Vec3b rgb = synth::encode(synth::shade(texture(x, y), cv::Vec3f(0, 0, 1), true, light));
      expected.at<cv::Vec3b>(r, c) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
    }
  EXPECT_EQ(cv::countNonZero(o.holes), 0);
  const double p = psnr(o.image, expected);
  EXPECT_GE(p, 25.0) << "PSNR " << p;
}

TEST(Stage1, ASingleObliqueViewTakesTheFallbackAndSaysWhy) {
  test::TempDir d;
  auto w = tiny_world();
  synth::write_world(w, d.path());
  const std::string id = synth::world_ids(w).train[0];
  RenderInput in;
  in.images = {(fs::path(d.path()) / "train/drone" / id / "image-01.jpeg").string()};
  in.work_dir = d.file("work");
  OrthoOptions o;
  RenderResult r = render_ortho(in, o);
  EXPECT_EQ(r.sidecar["path"], "perspective");
  EXPECT_NE(r.sidecar["reason"].get<std::string>().find("reconstruction failed"), std::string::npos)
      << r.sidecar.dump();
  EXPECT_EQ(r.image.cols, o.finish.output_size);
  // With its known pose, the view's pitch and altitude come from the pose.
  in.poses_dir = (fs::path(d.path()) / "synthetic" / id / "sparse").string();
  o.min_cloud_points = 1 << 30;  // force the fallback
  r = render_ortho(in, o);
  EXPECT_EQ(r.sidecar["view_meta"]["source"], "pose");
  EXPECT_NEAR(r.sidecar["view_meta"]["pitch_deg"].get<double>(), w.pitches_deg[0], 0.5);
}

TEST(Stage1, KnownPosesAndMetricDepthRenderThePlace) {
  test::TempDir d;
  auto w = tiny_world();
  synth::write_world(w, d.path());
  const std::string id = synth::world_ids(w).train[0];
  const fs::path r(d.path());
  RenderInput in;
  for (int k = 1; k <= 6; ++k) {
    in.images.push_back((r / "train/drone" / id / fmt::format("image-{:02d}.jpeg", k)).string());
    in.depth_maps.push_back((r / "synthetic" / id / "depth" / fmt::format("image-{:02d}.png", k)).string());
  }
  in.poses_dir = (r / "synthetic" / id / "sparse").string();
  in.depth_png_scale_m = 0.01;
  OrthoOptions o;
  const RenderResult res = render_ortho(in, o);
  EXPECT_EQ(res.sidecar["path"], "ortho_layered");
  EXPECT_EQ(res.sidecar["geometry"], "known_poses+depth_fusion");
  EXPECT_TRUE(res.sidecar["metric"].get<bool>());
  EXPECT_LT(res.sidecar["plane"]["rmse"].get<double>(), 0.05);
  EXPECT_LT(res.sidecar["hole_fraction_cropped"].get<double>(), 0.3);
  EXPECT_TRUE(res.per_image.empty());

  // render.per_image: one prompt per image, each framed where that image looks, at the place's
  // resolution; the place's own prompt is still made.
  o.per_image = true;
  const RenderResult each = render_ortho(in, o);
  ASSERT_EQ(each.per_image.size(), in.images.size());
  EXPECT_EQ(cv::norm(each.image, res.image, cv::NORM_INF), 0.0);
  const auto& framings = each.sidecar["per_image"];
  ASSERT_EQ(framings.size(), in.images.size());
  double spread = 0;
  for (const auto& f : framings) {
    const cv::Mat& im = each.per_image.at(f["image"].get<std::string>());
    EXPECT_EQ(im.size(), res.image.size());
    EXPECT_LT(f["hole_fraction"].get<double>(), 0.5);
    spread =
        std::max(spread, std::hypot(f["center_uv_m"][0].get<double>() - each.sidecar["center_uv_m"][0].get<double>(),
                                    f["center_uv_m"][1].get<double>() - each.sidecar["center_uv_m"][1].get<double>()));
  }
  EXPECT_GT(spread, 0.0);  // the images look at points of their own
}

}  // namespace
}  // namespace dul
