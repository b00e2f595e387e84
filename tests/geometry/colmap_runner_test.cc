// The COLMAP runner's mapper retries, against a stand-in `colmap` program whose mapper writes a
// prepared model per --random_seed: deterministic, and without COLMAP installed.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include <sys/stat.h>

#include "core/error.h"
#include "core/formats/colmap_model.h"
#include "geometry/colmap_runner.h"
#include "tests/geometry/colmap_db_fixture.h"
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
    for (const auto& [seed, views] : models)
      colmap::write_text_model(d.file(fmt::format("fix/{}", seed)), model_of(views));
    test::write_text(exe, fmt::format(R"sh(#!/bin/sh
cmd=$1; shift
all="$*"
[ "$cmd" = -h ] && {{ echo "COLMAP (without CUDA)"; exit 0; }}
while [ $# -gt 0 ]; do
  case $1 in --random_seed) seed=$2;; --output_path) out=$2;; --database_path) db=$2;; esac
  shift 2
done
# The extractor "extracts": a prepared database of descriptors, when the test wrote one.
[ "$cmd" = feature_extractor ] && [ -f {fix}/features.db ] && cp {fix}/features.db "$db"
# The matcher "matches" (or verifies what it was given): a prepared database, when the test wrote one.
[ "$cmd" = matches_importer ] && echo "$all" >> {log}.importer
[ "$cmd" = matches_importer ] && [ -f {fix}/fail-second-importer ] && case "$all" in *raw_matches-2.txt*) exit 1;; esac
[ "$cmd" = exhaustive_matcher ] || [ "$cmd" = matches_importer ] && [ -f {fix}/database.db ] && cp {fix}/database.db "$db"
[ "$cmd" = mapper ] || exit 0
echo $seed >> {log}
[ -d {fix}/$seed ] || exit 1
cp -r {fix}/$seed "$out/0"
)sh",
                                      fmt::arg("log", seeds_log), fmt::arg("fix", d.file("fix"))));
    ::chmod(exe.c_str(), 0755);
    for (int k = 1; k <= 10; ++k) images.push_back(d.file(fmt::format("views/v{:02d}.jpg", k)));
  }
  std::string seeds() const { return fs::exists(seeds_log) ? test::read_text(seeds_log) : ""; }
  // The matcher's verified pairs, between views v01..v10.
  void verified(const std::vector<VerifiedPair>& pairs) const {
    std::vector<std::string> names;
    for (const auto& img : images) names.push_back(fs::path(img).filename().string());
    test::write_colmap_database(d.file("fix/database.db"), names, pairs);
  }
  // The extractor's descriptors: views v01..v<shared> share 40 (with small noise), the others none.
  void features(size_t shared_views = 4) const {
    std::mt19937 rng(5);
    std::vector<std::vector<uint8_t>> shared;
    for (int r = 0; r < 40; ++r) shared.push_back(test::random_sift_descriptor(rng));
    std::vector<std::string> names;
    std::vector<ViewDescriptors> views;
    for (size_t k = 0; k < images.size(); ++k) {
      ViewDescriptors v{fs::path(images[k]).filename().string(), 40, {}};
      for (int r = 0; r < 40; ++r) {
        auto desc = k < shared_views ? shared[r] : test::random_sift_descriptor(rng);
        desc[(r + k) % 128] = static_cast<uint8_t>(std::min(255, desc[(r + k) % 128] + 2));
        v.data.insert(v.data.end(), desc.begin(), desc.end());
      }
      names.push_back(v.name);
      views.push_back(std::move(v));
    }
    test::write_colmap_database(d.file("fix/features.db"), names, {}, views);
  }
  std::string importer_calls() const {
    return fs::exists(seeds_log + ".importer") ? test::read_text(seeds_log + ".importer") : "";
  }
};

ColmapOptions options_for(const FakeColmap& f, DescriptorMatching matching = DescriptorMatching::Colmap) {
  ColmapOptions o;
  o.executable = f.exe;
  o.matching = matching;  // COLMAP's by default: most stand-ins extract no features for dul to match
  // One importer: the stand-in's copies its one prepared database whatever share of the list it
  // is given (the split over importers runs with real COLMAP: colmap_test.cc).
  o.threads = 1;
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

// A folder that mixes places: the mapper aims at the largest group of views that verified
// matches join (4 of 10 here), so its first model of 4 views ends the retries.
TEST(ColmapRunner, TheRetriesAimAtTheLargestGroupOfMatchedViews) {
  FakeColmap f({{0, 4}, {1, 4}});
  f.verified({{"v01.jpg", "v03.jpg", 500},
              {"v03.jpg", "v06.jpg", 300},
              {"v06.jpg", "v09.jpg", 90},
              {"v02.jpg", "v05.jpg", 640},
              {"v04.jpg", "v08.jpg", 700},
              {"v07.jpg", "v10.jpg", 12}});
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), options_for(f));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(f.seeds(), "0\n");
  EXPECT_EQ(r.registered, 4);
  ASSERT_EQ(r.scene_groups.size(), 5u);  // 4, 2, 2, and v07 and v10 alone (12 matches join nothing)
  EXPECT_EQ(r.scene_groups[0], (std::vector<std::string>{"v01.jpg", "v03.jpg", "v06.jpg", "v09.jpg"}));
  EXPECT_EQ(r.scene_groups[1], (std::vector<std::string>{"v02.jpg", "v05.jpg"}));
  EXPECT_EQ(r.scene_groups[4], (std::vector<std::string>{"v10.jpg"}));
}

TEST(ColmapRunner, ViewsThatShareNoMatchesFailBeforeTheMapper) {
  FakeColmap f({{0, 10}});
  f.verified({{"v01.jpg", "v02.jpg", 500}, {"v05.jpg", "v06.jpg", 300}});
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), options_for(f));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, "no 3 of the 10 views share verified matches (the largest group has 2)");
  EXPECT_EQ(r.mapper_runs, 0);
  EXPECT_EQ(f.seeds(), "");
}

// dul's own matching (the default): the descriptors COLMAP extracted are matched in LibTorch,
// written as COLMAP's raw match list, and COLMAP's matches_importer verifies them.
TEST(ColmapRunner, DulsMatchesOfTheExtractedFeaturesGoToColmapsVerification) {
  FakeColmap f({{0, 4}});
  f.features();
  f.verified({{"v01.jpg", "v02.jpg", 40},
              {"v01.jpg", "v03.jpg", 40},
              {"v01.jpg", "v04.jpg", 40},
              {"v02.jpg", "v03.jpg", 40},
              {"v02.jpg", "v04.jpg", 40},
              {"v03.jpg", "v04.jpg", 40}});
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), options_for(f, DescriptorMatching::Libtorch));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.matching, "libtorch");
  EXPECT_EQ(r.registered, 4);
  const std::string calls = f.importer_calls();
  EXPECT_NE(calls.find("--match_type raw"), std::string::npos) << calls;
  EXPECT_NE(calls.find(f.d.file("work/raw_matches.txt")), std::string::npos) << calls;
  // The list holds the six pairs of the four views that share descriptors, 40 matches each.
  const std::string list = test::read_text(f.d.file("work/raw_matches.txt"));
  EXPECT_EQ(std::count(list.begin(), list.end(), '\n'), 6 * (1 + 40 + 1)) << list.substr(0, 200);
  EXPECT_EQ(list.rfind("v01.jpg v02.jpg\n0 0\n1 1\n", 0), 0u) << list.substr(0, 200);
  EXPECT_EQ(list.find("v05.jpg"), std::string::npos);
  for (const char* part : {"features", "matching", "verification", "mapper"})
    EXPECT_TRUE(r.step_seconds.count(part)) << part;
}

// COLMAP's importer skips a pair it cannot read and exits 0: a database that lacks a listed
// pair afterwards is a failed import, and COLMAP's own matcher matches instead.
TEST(ColmapRunner, AnImportThatLosesPairsFallsBackToColmapsMatcher) {
  FakeColmap f({{0, 4}});
  f.features();
  f.verified({{"v01.jpg", "v02.jpg", 40}, {"v02.jpg", "v03.jpg", 40}, {"v03.jpg", "v04.jpg", 40}});  // 3 of 6
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), options_for(f, DescriptorMatching::Libtorch));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.matching, "colmap");
  EXPECT_NE(f.importer_calls(), "");  // dul's matches were tried first
  EXPECT_EQ(r.registered, 4);
  EXPECT_FALSE(fs::exists(f.d.file("work/features.db")));
}

// With several importers (seven views share features: 21 pairs, two lists), one that fails
// fails dul's matching: the database is restored, no copy is left, and COLMAP's matcher matches.
TEST(ColmapRunner, AFailedImporterOfSeveralFallsBackAndLeavesNoCopies) {
  FakeColmap f({{0, 7}});
  f.features(7);
  std::vector<VerifiedPair> all;
  for (int a = 1; a <= 7; ++a)
    for (int b = a + 1; b <= 7; ++b) all.push_back({fmt::format("v{:02d}.jpg", a), fmt::format("v{:02d}.jpg", b), 40});
  f.verified(all);
  test::write_text(f.d.file("fix/fail-second-importer"), "");
  ColmapOptions o = options_for(f, DescriptorMatching::Libtorch);
  o.threads = 2;
  const ColmapResult r = run_colmap(f.images, f.d.file("work"), o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.matching, "colmap");
  const std::string calls = f.importer_calls();
  EXPECT_NE(calls.find("raw_matches-1.txt"), std::string::npos) << calls;
  EXPECT_NE(calls.find("raw_matches-2.txt"), std::string::npos) << calls;
  EXPECT_TRUE(fs::exists(f.d.file("work/logs/matches_importer-2.log")));
  for (const char* left : {"work/features.db", "work/verify-1.db", "work/verify-2.db"})
    EXPECT_FALSE(fs::exists(f.d.file(left))) << left;
  EXPECT_EQ(r.registered, 7);
}

TEST(ColmapRunner, SequentialMatchingNeedsColmapsMatcher) {
  ColmapOptions o;
  o.matcher = Matcher::Sequential;
  try {
    o.validate();
    FAIL() << "no error";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("matching: colmap"), std::string::npos) << e.what();
  }
  o.matching = DescriptorMatching::Colmap;
  EXPECT_NO_THROW(o.validate());
}

}  // namespace
}  // namespace dul
