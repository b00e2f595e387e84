// COLMAP integration: run for real when the colmap executable is present (skipped otherwise).
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "core/io/image_io.h"
#include "core/runtime/subprocess.h"
#include "datasets/synthetic/world.h"
#include "geometry/colmap_runner.h"
#include "geometry/ortho_pipeline.h"
#include "tests/geometry/colmap_world_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// Synthetic ground-truth depth turned into what a relative depth model gives: normalised
// inverse depth, with no scale or shift known.
void write_relative_prior(const std::string& depth_cm_png, const std::string& out) {
  const cv::Mat z = read_image(depth_cm_png, cv::IMREAD_UNCHANGED);
  double lo = 1e9, hi = 0;
  for (int r = 0; r < z.rows; ++r)
    for (int c = 0; c < z.cols; ++c)
      if (const uint16_t v = z.at<uint16_t>(r, c)) {
        lo = std::min(lo, 1.0 / v);
        hi = std::max(hi, 1.0 / v);
      }
  cv::Mat p(z.size(), CV_16U, cv::Scalar(0));
  for (int r = 0; r < z.rows; ++r)
    for (int c = 0; c < z.cols; ++c)
      if (const uint16_t v = z.at<uint16_t>(r, c))
        p.at<uint16_t>(r, c) = static_cast<uint16_t>(1 + (1.0 / v - lo) / (hi - lo) * 65534);
  write_image(out, p);
}

TEST(Colmap, SyntheticViewsRegisterAndDepthPriorsAlignToThem) {
  if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  test::TempDir d;
  const auto w = test::write_colmap_world(d.path(), 16);
  const std::string id = synth::world_ids(w).train[0];
  const fs::path r(d.path());
  RenderInput in;
  for (int k = 1; k <= 16; ++k) {
    const std::string name = fmt::format("image-{:02d}", k);
    in.images.push_back((r / "train/drone" / id / (name + ".jpeg")).string());
    write_relative_prior((r / "synthetic" / id / "depth" / (name + ".png")).string(),
                         d.file("priors/" + name + ".depth.png"));
    in.depth_maps.push_back(d.file("priors/" + name + ".depth.png"));
  }
  in.work_dir = d.file("work");
  // COLMAP 3.10's matches vary from run to run, and with some of them mapper seed 0 ends at 2
  // views (about 1 run in 4 here): the runner retries with the next seeds (ColmapRunner.*).
  OrthoOptions o;
  o.colmap.threads = 2;  // so that two importers verify halves of dul's match list, merged after
  const RenderResult res = render_ortho(in, o);
  ASSERT_EQ(res.sidecar["path"], "ortho_layered") << res.sidecar.dump(1);
  EXPECT_EQ(res.sidecar["geometry"], "colmap+depth_fusion");
  EXPECT_EQ(res.sidecar["fusion"]["fused_views"].get<int>(), 16);
  EXPECT_EQ(res.sidecar["colmap"]["registered"].get<int>(), 16) << res.sidecar["colmap"].dump();
  // dul matched the features (the default), COLMAP verified; the sidecar says where time went.
  EXPECT_EQ(res.sidecar["colmap"]["matching"], "libtorch");
  for (const char* log : {"matches_importer-1.log", "matches_importer-2.log"})
    EXPECT_TRUE(fs::exists(d.file("work/colmap/logs/") + log)) << log;
  for (const char* part : {"colmap_features", "colmap_matching", "colmap_verification", "colmap_mapper"})
    EXPECT_TRUE(res.sidecar["timings_s"].contains(part)) << part << " " << res.sidecar["timings_s"].dump();
  EXPECT_LT(res.sidecar["hole_fraction_cropped"].get<double>(), 0.2);
}

TEST(Colmap, RealSampleImagesRegisterAndTheOrthophotoIsNotMostlyHoles) {
  if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  const std::string shared = test::shared_dir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data not present";
  test::TempDir d;
  // The sample folder mixes drone views (00..09.jpg) and satellite tiles (s00..): link the views.
  fs::create_directories(d.file("views"));
  RenderInput in;
  for (int k = 0; k < 10; ++k) {
    const std::string name = fmt::format("{:02d}.jpg", k);
    fs::create_symlink(fs::path(shared) / "data/university1652-4k-sample/00" / name, d.file("views/" + name));
    in.images.push_back(d.file("views/" + name));
  }
  in.work_dir = d.file("work");
  OrthoOptions o;
  const RenderResult res = render_ortho(in, o);
  ASSERT_EQ(res.sidecar["path"], "ortho_layered") << res.sidecar.dump(1);
  const colmap::Model m = colmap::read_model(d.file("work/colmap/sparse/0"));
  EXPECT_GE(m.images.size(), 8u);
  // The cloud alone leaves about half the crop empty (0.47 measured); the ground fill leaves 0.02.
  EXPECT_GT(res.sidecar["ground_fill"]["cloud_hole_fraction_cropped"].get<double>(), 0.3) << res.sidecar.dump(1);
  EXPECT_LT(res.sidecar["hole_fraction_cropped"].get<double>(), 0.1) << res.sidecar.dump(1);
}

// Sample folder 02 mixes places: six views of one building (00, 02, 05-08), two of a chapel
// (03, 09), and two of other places (docs/stage1.md, "The real sample places"). COLMAP's
// verified matches say so, and one mapper run registers the largest group whole.
TEST(Colmap, ARealFolderOfSeveralPlacesIsReportedAndItsLargestGroupRegistered) {
  if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  const std::string shared = test::shared_dir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data not present";
  test::TempDir d;
  std::vector<std::string> images;
  for (int k = 0; k < 10; ++k) {
    const std::string name = fmt::format("{:02d}.jpg", k);
    fs::create_directories(d.file("views"));
    fs::create_symlink(fs::path(shared) / "data/university1652-4k-sample/02" / name, d.file("views/" + name));
    images.push_back(d.file("views/" + name));
  }
  const ColmapResult r = run_colmap(images, d.file("work"), ColmapOptions{});
  ASSERT_TRUE(r.ok) << r.reason;
  ASSERT_GE(r.scene_groups.size(), 3u);
  EXPECT_EQ(r.scene_groups[0], (std::vector<std::string>{"00.jpg", "02.jpg", "05.jpg", "06.jpg", "07.jpg", "08.jpg"}));
  EXPECT_EQ(r.registered, 6);
  EXPECT_EQ(r.mapper_runs, 1);
}

}  // namespace
}  // namespace dul
