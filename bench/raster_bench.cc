// Stage 1 throughput: the layered rasteriser at 1M and 10M points against the baseline of a
// plain nearest-pixel z-buffer projection of the same points (the cheapest orthographic
// render); at 1M points on a 0.1 m grid over 100 x 100 m also against CloudCompare's
// `-RASTERIZE -PROJ MAX` when it is installed (Debian's `cloudcompare`); the ground-plane fit on
// 500 k points, on a sample and on all of them; and the whole render of one synthetic place split
// by step.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "bench/bench_util.h"
#include "core/config/loader.h"
#include "core/formats/ply.h"
#include "core/runtime/rng.h"
#include "datasets/synthetic/world.h"
#include "geometry/ground_plane.h"
#include "geometry/layered_raster.h"
#include "geometry/ortho_pipeline.h"

namespace fs = std::filesystem;
using namespace dul;

namespace {

struct Cloud {
  std::vector<Eigen::Vector3f> uvh;
  std::vector<std::array<uint8_t, 3>> rgb;
};

// Ground and flat roofs at 12 m on a 40 m pattern, over [-half, half]^2 metres.
Cloud make_cloud(size_t n, double half = 100) {
  Rng rng(1);
  Cloud c;
  c.uvh.reserve(n);
  c.rgb.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const float u = static_cast<float>(rng.uniform(-half, half)), v = static_cast<float>(rng.uniform(-half, half));
    const bool roof = std::fmod(std::abs(u), 40.0f) < 15 && std::fmod(std::abs(v), 40.0f) < 15;
    c.uvh.emplace_back(
        u, v, roof ? 12.0f + static_cast<float>(rng.uniform(0, 0.5)) : static_cast<float>(rng.uniform(-0.05, 0.05)));
    c.rgb.push_back(
        {static_cast<uint8_t>(rng.next()), static_cast<uint8_t>(rng.next()), static_cast<uint8_t>(rng.next())});
  }
  return c;
}

// Baseline: each point writes its colour to its pixel when it is the highest there.
void zbuffer(const Cloud& c, const OrthoGrid& g, cv::Mat& img, cv::Mat& z) {
  img.setTo(cv::Scalar::all(0));
  z.setTo(cv::Scalar(-1e30));
  const double fr = g.fine_res(), u0 = g.u_min(), v1 = g.v_max();
  for (size_t i = 0; i < c.uvh.size(); ++i) {
    const int x = static_cast<int>((c.uvh[i][0] - u0) / fr), y = static_cast<int>((v1 - c.uvh[i][1]) / fr);
    if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
    float& zz = z.at<float>(y, x);
    if (c.uvh[i][2] > zz) {
      zz = c.uvh[i][2];
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(c.rgb[i][2], c.rgb[i][1], c.rgb[i][0]);
    }
  }
}

// CloudCompare on the same cloud and grid, as a whole process: seconds with -RASTERIZE and with
// the load alone (its start-up and PLY reading), or nothing when it is not installed.
std::optional<std::pair<double, double>> cloudcompare(const Cloud& c, double step) {
  if (std::system("command -v CloudCompare > /dev/null 2>&1") != 0) return std::nullopt;
  const fs::path ply = fs::temp_directory_path() / "dul_bench_cc.ply";
  PointCloud pc;
  pc.reserve(c.uvh.size());
  for (size_t i = 0; i < c.uvh.size(); ++i)
    pc.add(c.uvh[i][0], c.uvh[i][1], c.uvh[i][2], c.rgb[i][0], c.rgb[i][1], c.rgb[i][2]);
  write_ply(ply.string(), pc);
  const std::string base = "cd " + fs::temp_directory_path().string() +
                           " && QT_QPA_PLATFORM=offscreen CloudCompare -SILENT -AUTO_SAVE OFF -O " + ply.string();
  auto timed = [&](const std::string& cmd) {
    std::vector<double> t;
    for (int k = 0; k < 3; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      if (std::system((cmd + " > /dev/null 2>&1").c_str()) != 0) return -1.0;
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    return t[1];
  };
  const double whole = timed(base + fmt::format(" -RASTERIZE -GRID_STEP {} -PROJ MAX -OUTPUT_RASTER_RGB", step));
  const double load = timed(base);
  fs::remove(ply);
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    if (e.path().filename().string().rfind("dul_bench_cc", 0) == 0) fs::remove(e.path());
  if (whole < 0 || load < 0) return std::nullopt;
  return std::make_pair(whole, load);
}

// A reconstruction's cloud as RANSAC meets it: a slightly tilted ground that holds only 7% of
// the points, roofs, and clutter (trees, facades, noise) over 30 m of height, so that the lower
// half holds about one inlier in seven and RANSAC runs well over a thousand iterations.
PointCloud plane_scene(size_t n) {
  Rng rng(2);
  PointCloud c;
  c.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double u = rng.uniform(-100, 100), v = rng.uniform(-100, 100), pick = rng.uniform(0, 1);
    const bool roof = std::fmod(std::abs(u), 40.0) < 15 && std::fmod(std::abs(v), 40.0) < 15;
    double h = rng.uniform(-3, 30);
    if (pick < 0.07)
      h = rng.uniform(-0.05, 0.05);
    else if (pick < 0.2 && roof)
      h = 12 + rng.uniform(0, 0.5);
    c.add(static_cast<float>(u), static_cast<float>(v + 0.05 * u), static_cast<float>(h + 0.02 * v), 100, 100, 100);
  }
  return c;
}

}  // namespace

int main() {
  bench::setup_threads();
  RasterOptions o;
  for (size_t n : {size_t(1000000), size_t(10000000)}) {
    const Cloud c = make_cloud(n);
    // The resolution the rasteriser would choose for this density (ground points only).
    const double r = std::sqrt(200.0 * 200.0 / (static_cast<double>(n) * 0.6 / o.points_per_pixel));
    const OrthoGrid g = make_grid(0, 0, 200, 200, r, o.supersample);
    cv::Mat img(g.fine_height(), g.fine_width(), CV_8UC3), z(g.fine_height(), g.fine_width(), CV_32F);
    auto base = bench::measure([&] { zbuffer(c, g, img, z); }, 1.0, 2);
    auto layered = bench::measure([&] { rasterize_layers(c.uvh, c.rgb, g, o); }, 1.0, 2);
    fmt::print("{} points, output {}x{} (splatting grid {}x{}):\n", n, g.width, g.height, g.fine_width(),
               g.fine_height());
    bench::report("  baseline: nearest-pixel z-buffer", base, nullptr,
                  fmt::format("{:.1f} Mpoints/s", n / base.median_s / 1e6));
    bench::report("  layered rasteriser (roof + ground, splats)", layered, &base,
                  fmt::format("{:.1f} Mpoints/s", n / layered.median_s / 1e6));
  }

  {
    // The case: 1 M points, a 0.1 m output grid over 100 x 100 m.
    const Cloud c = make_cloud(1000000, 50);
    const OrthoGrid g = make_grid(0, 0, 100, 100, 0.1, o.supersample);
    cv::Mat img(g.fine_height(), g.fine_width(), CV_8UC3), z(g.fine_height(), g.fine_width(), CV_32F);
    auto base = bench::measure([&] { zbuffer(c, g, img, z); }, 1.0, 2);
    auto layered = bench::measure([&] { rasterize_layers(c.uvh, c.rgb, g, o); }, 1.0, 2);
    fmt::print("1000000 points, 0.1 m over 100 x 100 m: output {}x{} (splatting grid {}x{}):\n", g.width, g.height,
               g.fine_width(), g.fine_height());
    bench::report("  baseline: nearest-pixel z-buffer", base);
    bench::report("  layered rasteriser (roof + ground, splats)", layered, &base);
    if (const auto cc = cloudcompare(c, 0.1)) {
      fmt::print(
          "  CloudCompare -RASTERIZE -PROJ MAX, whole process: {:.3f} s (loading alone {:.3f} s, so {:.3f} s "
          "rasterising); layered rasteriser / CloudCompare: {:.3f} (whole), {:.3f} (rasterising)\n",
          cc->first, cc->second, cc->first - cc->second, layered.median_s / cc->first,
          layered.median_s / std::max(1e-3, cc->first - cc->second));
    } else {
      fmt::print("  CloudCompare: not installed (apt-get install cloudcompare), not compared\n");
    }
  }
  {
    const PointCloud cloud = plane_scene(500000);
    PlaneFitOptions all;
    all.sample_points = 0;
    const PlaneFitOptions sampled;
    auto t_all = bench::measure([&] { fit_ground_plane(cloud, all, {}); }, 1.0, 1);
    auto t_sampled = bench::measure([&] { fit_ground_plane(cloud, sampled, {}); }, 1.0, 2);
    const GroundPlane a = fit_ground_plane(cloud, all, {}), b = fit_ground_plane(cloud, sampled, {});
    fmt::print(
        "ground plane of 500000 points (RANSAC up to {} iterations; inliers {} and {} of {}, normals {:.4f} "
        "degrees apart):\n",
        all.max_iterations, a.inliers, b.inliers, a.fitted,
        std::acos(std::min(1.0, a.normal.dot(b.normal))) * 180 / M_PI);
    bench::report("  RANSAC on all the lower points", t_all);
    bench::report(fmt::format("  on {} of them, refined on all", sampled.sample_points), t_sampled, &t_all);
  }

  // One synthetic place, University-1652-like: 24 views of 256 px, known poses and metric depth.
  const fs::path dir = fs::temp_directory_path() / "dul_bench_place";
  fs::remove_all(dir);
  auto w = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  w.train_places = 1;
  w.test_places = 1;
  w.distractor_places = 0;
  w.drone_size = 256;
  w.azimuth_steps = 8;
  w.altitudes_m = {110, 90, 70};
  w.pitches_deg = {58, 50, 42};
  w.scene.cell_m = 0.25;
  synth::write_world(w, dir.string());
  const std::string id = synth::world_ids(w).train[0];
  RenderInput in;
  for (int k = 1; k <= 24; ++k) {
    in.images.push_back((dir / "train/drone" / id / fmt::format("image-{:02d}.jpeg", k)).string());
    in.depth_maps.push_back((dir / "synthetic" / id / "depth" / fmt::format("image-{:02d}.png", k)).string());
  }
  in.poses_dir = (dir / "synthetic" / id / "sparse").string();
  in.depth_png_scale_m = 0.01;
  OrthoOptions oo;
  oo.finish.reference = (dir / "train/satellite").string();
  render_ortho(in, oo);  // warm-up (and the harmonisation reference's cache)
  const RenderResult res = render_ortho(in, oo);
  const auto& t = res.sidecar["timings_s"];
  const double total = t["total"].get<double>();
  fmt::print("whole render of one synthetic place (24 views of 256 px, {} points): {:.3f} s\n",
             res.sidecar["points"]["cloud"].get<int64_t>(), total);
  for (const char* step : {"geometry", "plane", "raster", "finish"})
    fmt::print("  {:<10} {:8.3f} s  {:5.1f}% of the total\n", step, t[step].get<double>(),
               100 * t[step].get<double>() / total);
  fs::remove_all(dir);
  return 0;
}
