#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/loader.h"
#include "core/error.h"
#include "core/io/image_io.h"
#include "datasets/synthetic/stage1_views.h"
#include "datasets/synthetic/world.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

synth::SynthOptions tiny_world(const std::string& format) {
  synth::SynthOptions o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  o.format = format;
  return o;
}

// The larger views are the world's own views at more pixels: same names and cameras, so one
// resized to the world's size matches the benchmark image up to sampling.
TEST(Stage1Views, SameViewsAtTheLargerSize) {
  test::TempDir d;
  const synth::SynthOptions o = tiny_world("university1652");
  synth::write_world(o, d.path());
  const int size = 3 * o.drone_size;
  const int n = synth::write_stage1_views(d.path(), size, 2);
  const auto ids = synth::world_ids(o);
  const size_t places = ids.train.size() + ids.test.size() + ids.distractors.size();
  const size_t per_place = o.altitudes_m.size() * static_cast<size_t>(o.azimuth_steps);
  EXPECT_EQ(static_cast<size_t>(n), places * per_place);

  const std::string id = ids.train.front();
  const fs::path views = fs::path(d.path()) / "synthetic" / id / synth::stage1_views_folder(size);
  for (const auto& e : fs::directory_iterator(fs::path(d.path()) / "train/drone" / id)) {
    const fs::path big = views / e.path().filename();
    ASSERT_TRUE(fs::exists(big)) << big;
    const cv::Mat b = read_image(big.string(), cv::IMREAD_COLOR), s = read_image(e.path().string(), cv::IMREAD_COLOR);
    EXPECT_EQ(b.cols, size);
    EXPECT_EQ(b.rows, size);
    cv::Mat down, diff;
    cv::resize(b, down, s.size(), 0, 0, cv::INTER_AREA);
    cv::absdiff(down, s, diff);
    EXPECT_LT(cv::mean(diff)[0], 12.0) << big;  // 8-bit levels: edges move by a sample, nothing more
  }
  // A second call keeps what exists.
  EXPECT_EQ(synth::write_stage1_views(d.path(), size, 2), 0);
}

TEST(Stage1Views, Sues200PerAltitude) {
  test::TempDir d;
  const synth::SynthOptions o = tiny_world("sues200");
  synth::write_world(o, d.path());
  synth::write_stage1_views(d.path(), 40, 2);
  for (int h : o.sues_altitudes)
    EXPECT_TRUE(fs::exists(fs::path(d.path()) / "synthetic/0001" / std::to_string(h) / synth::stage1_views_folder(40) /
                           "0.jpg"));
}

TEST(Stage1Views, NoWorldIsAClearError) {
  test::TempDir d;
  try {
    synth::write_stage1_views(d.path(), 64, 1);
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dul
