// The COLMAP runner's mapper retries, against a stand-in `colmap` program whose mapper writes a
// prepared model per --random_seed: deterministic, and without COLMAP installed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <sys/stat.h>

#include "core/formats/colmap_model.h"
#include "geometry/colmap_runner.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// A model of `views` registered views, each seeing every one of 60 points.
colmap::Model model_of(int views) {
  colmap::Model m;
  m.cameras[1] = colmap::Camera{1, "PINHOLE", 100, 100, {80, 80, 50, 50}};
  for (int k = 1; k <= views; ++k) {
    colmap::Image im;
    im.id = static_cast<uint32_t>(k);
    im.camera_id = 1;
    im.name = fmt::format("v{:02d}.jpg", k);
    im.t = {0.0, 0.0, 10.0 + k};
    m.images[im.id] = im;
  }
  for (uint64_t p = 1; p <= 60; ++p) m.points[p] = colmap::Point3D{p, {double(p), 0, 0}, {9, 9, 9}, 0.5, {}};
  return m;
}

// `models[seed]` = views of the model that seed gives; a seed not listed makes the mapper fail.
struct FakeColmap {
  test::TempDir d;
  std::string exe = d.file("colmap");
  std::string seeds_log = d.file("seeds.txt");
  std::vector<std::string> images;

  explicit FakeColmap(const std::map<int, int>& models) {
    for (const auto& [seed, views] : models) colmap::write_text_model(d.file(fmt::format("fix/{}", seed)), model_of(views));
    test::write_text(exe, fmt::format(R"sh(#!/bin/sh
cmd=$1; shift
[ "$cmd" = -h ] && {{ echo "COLMAP (without CUDA)"; exit 0; }}
[ "$cmd" = mapper ] || exit 0
while [ $# -gt 0 ]; do
  case $1 in --random_seed) seed=$2;; --output_path) out=$2;; esac
  shift 2
done
echo $seed >> {log}
[ -d {fix}/$seed ] || exit 1
cp -r {fix}/$seed "$out/0"
)sh", fmt::arg("log", seeds_log), fmt::arg("fix", d.file("fix"))));
    ::chmod(exe.c_str(), 0755);
    for (int k = 1; k <= 10; ++k) images.push_back(d.file(fmt::format("views/v{:02d}.jpg", k)));
  }
  std::string seeds() const { return test::read_text(seeds_log); }
};

ColmapOptions options_for(const FakeColmap& f) {
  ColmapOptions o;
  o.executable = f.exe;
  return o;
}

TEST(ColmapRunner, ATwoViewModelIsRetriedWithTheNextSeed) {
  FakeColmap f({{0, 2}, {1, 2}, {2, 10}, {3, 10}});
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), options_for(f));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.registered, 10);
  EXPECT_EQ(r.mapper_seed, 2);
  EXPECT_EQ(r.mapper_runs, 3);
  EXPECT_EQ(f.seeds(), "0\n1\n2\n");  // a complete model ends the retries
  EXPECT_EQ(r.model_dir, f.d.file("work/sparse/0"));
  EXPECT_EQ(colmap::read_model(r.model_dir).images.size(), 10u);
  EXPECT_FALSE(fs::exists(f.d.file("work/sparse-attempt")));
}

TEST(ColmapRunner, TheBestAttemptIsKeptNotTheLast) {
  FakeColmap f({{5, 6}, {6, 2}, {8, 4}});  // seed 7 fails outright
  ColmapOptions o = options_for(f);
  o.random_seed = 5;
  o.mapper_attempts = 4;
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(f.seeds(), "5\n6\n7\n8\n");  // 6 of 10 views is below complete_fraction 0.8: every attempt runs
  EXPECT_EQ(r.registered, 6);
  EXPECT_EQ(r.mapper_seed, 5);
  EXPECT_EQ(colmap::read_model(r.model_dir).images.size(), 6u);
}

TEST(ColmapRunner, TooFewViewsAfterEveryAttemptIsAFailureSayingSo) {
  FakeColmap f({{0, 2}, {1, 2}, {2, 2}});
  ColmapOptions o = options_for(f);
  o.mapper_attempts = 3;
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), o);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, "colmap registered 2 of 10 views (need 3)");
  EXPECT_EQ(r.mapper_runs, 3);
}

TEST(ColmapRunner, AMapperThatAlwaysFailsReportsItsLog) {
  FakeColmap f({});
  ColmapOptions o = options_for(f);
  o.mapper_attempts = 2;
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), o);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(f.seeds(), "0\n1\n");
  EXPECT_NE(r.reason.find("colmap mapper failed with exit code 1 (log: "), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace dul
