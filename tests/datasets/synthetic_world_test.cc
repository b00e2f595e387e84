#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "core/config/loader.h"
#include "core/formats/colmap_model.h"
#include "core/formats/ply.h"
#include "core/io/image_io.h"
#include "datasets/synthetic/world.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

synth::SynthOptions tiny(const std::string& format) {
  synth::SynthOptions o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  o.format = format;
  return o;
}

std::map<std::string, std::string> all_files(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = test::read_text(e.path().string());
  return out;
}

size_t count_dirs(const fs::path& p) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(p)) n += e.is_directory();
  return n;
}

size_t count_files(const fs::path& p) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(p)) n += e.is_regular_file();
  return n;
}

TEST(SyntheticWorld, SameSeedGivesByteIdenticalFilesWhateverTheThreads) {
  test::TempDir a, b;
  auto o = tiny("university1652");
  o.jobs = 1;
  synth::write_world(o, a.path());
  o.jobs = 3;
  synth::write_world(o, b.path());
  const auto fa = all_files(a.path()), fb = all_files(b.path());
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(fb.count(name) && fb.at(name) == bytes) << name;
  o.seed = 1;
  test::TempDir c;
  synth::write_world(o, c.path());
  EXPECT_NE(all_files(c.path()), fa);  // another seed, another world
}

TEST(SyntheticWorld, University1652LayoutAndCounts) {
  test::TempDir d;
  auto o = tiny("university1652");
  synth::write_world(o, d.path());
  const fs::path r(d.path());
  const auto ids = synth::world_ids(o);
  const size_t views = o.altitudes_m.size() * static_cast<size_t>(o.azimuth_steps);
  EXPECT_EQ(count_dirs(r / "train/drone"), 4u);
  EXPECT_EQ(count_dirs(r / "train/satellite"), 4u);
  EXPECT_EQ(count_dirs(r / "test/query_drone"), 3u);
  EXPECT_EQ(count_dirs(r / "test/query_satellite"), 3u);
  EXPECT_EQ(count_dirs(r / "test/gallery_satellite"), 5u);  // queries + distractors
  EXPECT_EQ(count_dirs(r / "test/gallery_drone"), 5u);
  for (const auto& id : ids.train) {
    EXPECT_TRUE(fs::exists(r / "train/satellite" / id / (id + ".jpg"))) << id;
    EXPECT_TRUE(fs::exists(r / "train/drone" / id / "image-01.jpeg")) << id;
    EXPECT_EQ(count_files(r / "train/drone" / id), views);
    EXPECT_EQ(id.size(), 4u);
  }
  for (const auto& id : ids.distractors) EXPECT_FALSE(fs::exists(r / "test/query_drone" / id));
  const cv::Mat sat =
      read_image((r / "train/satellite" / ids.train[0] / (ids.train[0] + ".jpg")).string(), cv::IMREAD_COLOR);
  EXPECT_EQ(sat.cols, o.satellite_size);
  const cv::Mat dr = read_image((r / "train/drone" / ids.train[0] / "image-01.jpeg").string(), cv::IMREAD_COLOR);
  EXPECT_EQ(dr.cols, o.drone_size);
}

TEST(SyntheticWorld, Sues200RawAndSplitLayouts) {
  test::TempDir d;
  auto o = tiny("sues200");
  synth::write_world(o, d.path());
  const fs::path r(d.path());
  const auto ids = synth::world_ids(o);
  EXPECT_EQ(ids.train.size() + ids.test.size(), static_cast<size_t>(o.scenes));
  EXPECT_EQ(count_dirs(r / "drone_view_512"), static_cast<size_t>(o.scenes));
  EXPECT_TRUE(fs::exists(r / "satellite-view/0001/0.png"));
  for (int h : o.sues_altitudes) {
    const fs::path hs = std::to_string(h);
    EXPECT_TRUE(fs::exists(r / "drone_view_512/0001" / hs / "0.jpg"));
    EXPECT_EQ(count_dirs(r / "Training" / hs / "drone"), ids.train.size());
    EXPECT_EQ(count_dirs(r / "Training" / hs / "satellite"), ids.train.size());
    EXPECT_EQ(count_dirs(r / "Testing" / hs / "query_drone"), ids.test.size());
    EXPECT_EQ(count_dirs(r / "Testing" / hs / "query_satellite"), ids.test.size());
    EXPECT_EQ(count_dirs(r / "Testing" / hs / "gallery_drone"), static_cast<size_t>(o.scenes));  // every scene
    EXPECT_EQ(count_dirs(r / "Testing" / hs / "gallery_satellite"), static_cast<size_t>(o.scenes));
    EXPECT_EQ(count_files(r / "Testing" / hs / "gallery_drone" / ids.test[0]), static_cast<size_t>(o.azimuth_steps));
  }
}

// Back-projecting the ground-truth depth with the written COLMAP pose lands on the scene's
// surface: poses, intrinsics and depth agree, which stage 1's depth fusion relies on.
TEST(SyntheticWorld, DepthPosesAndCloudAgree) {
  test::TempDir d;
  auto o = tiny("university1652");
  o.train_places = 1;
  o.test_places = 1;
  o.distractor_places = 0;
  synth::write_world(o, d.path());
  const auto ids = synth::world_ids(o);
  const fs::path gt = fs::path(d.path()) / "synthetic" / ids.train[0];
  const colmap::Model m = colmap::read_text_model((gt / "sparse").string());
  ASSERT_EQ(m.images.size(), o.altitudes_m.size() * static_cast<size_t>(o.azimuth_steps));
  const PointCloud cloud = read_ply((gt / "cloud.ply").string());
  ASSERT_GT(cloud.size(), 1000u);
  // Height of the cloud's top surface per 1 m cell.
  std::map<std::pair<int, int>, float> top;
  for (const auto& p : cloud.xyz) {
    auto key = std::make_pair(static_cast<int>(std::floor(p[0])), static_cast<int>(std::floor(p[1])));
    top[key] = std::max(top.count(key) ? top[key] : -1.0f, p[2]);
  }
  int checked = 0, close = 0;
  for (const auto& [id, im] : m.images) {
    const colmap::Camera& cam = m.cameras.at(im.camera_id);
    const cv::Mat depth =
        read_image((gt / "depth" / (fs::path(im.name).stem().string() + ".png")).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat lab =
        read_image((gt / "semantics" / (fs::path(im.name).stem().string() + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16U);
    const auto R = im.rotation();
    const auto C = im.center();
    for (int v = 1; v < depth.rows; v += 3)
      for (int u = 1; u < depth.cols; u += 3) {
        const double z = depth.at<uint16_t>(v, u) * 0.01;
        if (z <= 0 || lab.at<uint8_t>(v, u) != 3) continue;  // roofs: their top is the local maximum
        const double xc = (u + 0.5 - cam.cx()) / cam.fx() * z, yc = (v + 0.5 - cam.cy()) / cam.fy() * z;
        // world = R^T (x_cam) + C
        const double X = R[0] * xc + R[3] * yc + R[6] * z + C[0], Y = R[1] * xc + R[4] * yc + R[7] * z + C[1],
                     Z = R[2] * xc + R[5] * yc + R[8] * z + C[2];
        auto key = std::make_pair(static_cast<int>(std::floor(X)), static_cast<int>(std::floor(Y)));
        if (!top.count(key)) continue;
        ++checked;
        close += std::abs(top[key] - Z) < 1.0;
      }
  }
  ASSERT_GT(checked, 50);
  EXPECT_GT(static_cast<double>(close) / checked, 0.85) << close << " of " << checked;
}

}  // namespace
}  // namespace dul
