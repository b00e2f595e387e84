// Stage 1 throughput: the layered rasteriser at 1M and 10M points against the baseline of a
// plain nearest-pixel z-buffer projection of the same points (the cheapest orthographic
// render), and the whole render of one synthetic place split by step.
#include <filesystem>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "bench/bench_util.h"
#include "core/config/loader.h"
#include "core/rng.h"
#include "datasets/synthetic/world.h"
#include "geometry/layered_raster.h"
#include "geometry/ortho_pipeline.h"

namespace fs = std::filesystem;
using namespace dul;

namespace {

struct Cloud {
  std::vector<Eigen::Vector3f> uvh;
  std::vector<std::array<uint8_t, 3>> rgb;
};

Cloud make_cloud(size_t n) {
  Rng rng(1);
  Cloud c;
  c.uvh.reserve(n);
  c.rgb.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const float u = static_cast<float>(rng.uniform(-100, 100)), v = static_cast<float>(rng.uniform(-100, 100));
    const bool roof = std::fmod(std::abs(u), 40.0f) < 15 && std::fmod(std::abs(v), 40.0f) < 15;
    c.uvh.emplace_back(u, v, roof ? 12.0f + static_cast<float>(rng.uniform(0, 0.5)) : static_cast<float>(rng.uniform(-0.05, 0.05)));
    c.rgb.push_back({static_cast<uint8_t>(rng.next()), static_cast<uint8_t>(rng.next()), static_cast<uint8_t>(rng.next())});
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
    fmt::print("{} points, output {}x{} (splatting grid {}x{}):\n", n, g.width, g.height, g.fine_width(), g.fine_height());
    bench::report("  baseline: nearest-pixel z-buffer", base, nullptr, fmt::format("{:.1f} Mpoints/s", n / base.median_s / 1e6));
    bench::report("  layered rasteriser (roof + ground, splats)", layered, &base,
                  fmt::format("{:.1f} Mpoints/s", n / layered.median_s / 1e6));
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
    fmt::print("  {:<10} {:8.3f} s  {:5.1f}% of the total\n", step, t[step].get<double>(), 100 * t[step].get<double>() / total);
  fs::remove_all(dir);
  return 0;
}
