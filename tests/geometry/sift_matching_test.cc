// dul's LibTorch SIFT matcher (geometry/sift_matching.h) against COLMAP's rule written out as
// COLMAP's brute-force loop, and against COLMAP's own exhaustive matcher on the same database.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include "core/error.h"
#include "core/runtime/subprocess.h"
#include "datasets/synthetic/world.h"
#include "geometry/colmap_database.h"
#include "geometry/sift_matching.h"
#include "tests/geometry/colmap_db_fixture.h"
#include "tests/geometry/colmap_world_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using Match = std::array<uint32_t, 2>;

// COLMAP's brute-force one-way rule over integer dot products, one row of `a` against `b`.
int best_one_way(const ViewDescriptors& a, int row, const ViewDescriptors& b) {
  int best = 0, second = 0, best_col = -1;
  for (int c = 0; c < b.rows; ++c) {
    int dot = 0;
    for (int k = 0; k < 128; ++k) dot += a.data[row * 128 + k] * b.data[c * 128 + k];
    if (dot > best) {
      best_col = c;
      second = best;
      best = dot;
    } else if (dot > second) {
      second = dot;
    }
  }
  if (best_col < 0) return -1;
  const float norm = 1.0F / (512.0F * 512.0F);
  const float d1 = std::acos(std::min(norm * static_cast<float>(best), 1.0F));
  if (d1 > 0.7F) return -1;
  const float d2 = std::acos(std::min(norm * static_cast<float>(second), 1.0F));
  return d1 >= 0.8F * d2 ? -1 : best_col;
}

std::vector<Match> reference_matches(const ViewDescriptors& a, const ViewDescriptors& b) {
  std::vector<Match> out;
  for (int r = 0; r < a.rows; ++r) {
    const int c = best_one_way(a, r, b);
    if (c >= 0 && best_one_way(b, c, a) == r) out.push_back({static_cast<uint32_t>(r), static_cast<uint32_t>(c)});
  }
  return out;
}

// View 0 of random descriptors; each later view holds noisy copies of some of them (shuffled),
// near-twins that make the ratio test fail, and descriptors of its own.
std::vector<ViewDescriptors> overlapping_views(int views, int rows, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::vector<uint8_t>> base;
  for (int r = 0; r < rows; ++r) base.push_back(test::random_sift_descriptor(rng));
  std::vector<ViewDescriptors> out;
  std::normal_distribution<double> noise(0, 6);
  for (int v = 0; v < views; ++v) {
    ViewDescriptors d{"v" + std::to_string(v) + ".jpg", 0, {}};
    auto add = [&](std::vector<uint8_t> desc, double sigma) {
      for (auto& x : desc) x = static_cast<uint8_t>(std::clamp(std::round(x + sigma * noise(rng)), 0.0, 255.0));
      d.data.insert(d.data.end(), desc.begin(), desc.end());
      ++d.rows;
    };
    for (int r = 0; r < rows; ++r) {
      if (v > 0 && r % 3 == 0)
        add(test::random_sift_descriptor(rng), 0);  // not seen by view 0
      else
        add(base[r], v == 0 ? 0.0 : 1.0);
      if (v > 0 && r % 7 == 0) add(base[r], 1.0);  // a near-twin: ambiguous
    }
    out.push_back(std::move(d));
  }
  return out;
}

TEST(SiftMatching, EveryPairMatchesAsColmapsLoopDoesInOneBlockOrMany) {
  const auto views = overlapping_views(4, 90, 7);
  for (const int64_t block_bytes : {int64_t{32} << 20, int64_t{4096}}) {  // 4 KiB: blocks of 8 rows or fewer
    SiftMatchRule rule;
    rule.block_bytes = block_bytes;
    const auto pairs = match_every_pair(views, rule);
    std::map<std::pair<std::string, std::string>, std::vector<Match>> got;
    for (const auto& p : pairs) got[{p.first, p.second}] = p.matches;
    size_t total = 0;
    for (size_t i = 0; i < views.size(); ++i)
      for (size_t j = i + 1; j < views.size(); ++j) {
        auto want = reference_matches(views[i], views[j]);
        if (want.size() < 15) want.clear();
        total += want.size();
        const std::vector<Match>& have = got[std::make_pair(views[i].name, views[j].name)];
        EXPECT_EQ(have, want) << views[i].name << " " << views[j].name;
      }
    // The case has matches and rejections both: copies match, twins and strangers do not.
    EXPECT_GT(total, 6u * 30);
    EXPECT_LT(total, 6u * 90);
  }
}

// Exact twins tie (the ratio test rejects them, as COLMAP's >= does); a one-descriptor view has no
// second best (COLMAP's 0, an angle of pi/2); without the cross-check every row that passes
// one way is kept. min_matches 1 shows them all.
TEST(SiftMatching, TiesOneDescriptorViewsAndNoCrossCheck) {
  std::mt19937 rng(11);
  const auto a0 = test::random_sift_descriptor(rng), a1 = test::random_sift_descriptor(rng);
  auto join = [](std::initializer_list<std::vector<uint8_t>> ds) {
    std::vector<uint8_t> out;
    for (const auto& d : ds) out.insert(out.end(), d.begin(), d.end());
    return out;
  };
  const ViewDescriptors a{"a.jpg", 2, join({a0, a1})}, twins{"twins.jpg", 2, join({a0, a0})},
      one{"one.jpg", 1, join({a1})};
  SiftMatchRule rule;
  rule.min_matches = 1;
  auto pairs = match_every_pair({a, twins, one}, rule);
  ASSERT_EQ(pairs.size(), 1u);  // a-twins: a0's best is tied; twins-one: nothing alike
  EXPECT_EQ(pairs[0].second, "one.jpg");
  EXPECT_EQ(pairs[0].matches, (std::vector<Match>{{1, 0}}));
  // One way only: each twin's best in a is a0, unambiguously (a1 is far), so both rows pass.
  rule.cross_check = false;
  pairs = match_every_pair({twins, a}, rule);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].matches, (std::vector<Match>{{0, 0}, {1, 0}}));
  EXPECT_THROW(match_every_pair({ViewDescriptors{"short.jpg", 2, a0}, a}), Error);  // 128 bytes for 2 rows
}

TEST(SiftMatching, ViewsWithoutDescriptorsAndTheMatchList) {
  auto views = overlapping_views(2, 60, 3);
  views.insert(views.begin() + 1, ViewDescriptors{"empty.jpg", 0, {}});
  const auto pairs = match_every_pair(views);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].first, "v0.jpg");
  EXPECT_EQ(pairs[0].second, "v1.jpg");
  test::TempDir d;
  write_match_list(d.file("list.txt"), {{"a.jpg", "b.jpg", {{0, 5}, {3, 1}}}, {"a.jpg", "c.jpg", {{2, 2}}}});
  EXPECT_EQ(test::read_text(d.file("list.txt")), "a.jpg b.jpg\n0 5\n3 1\n\na.jpg c.jpg\n2 2\n\n");
}

// COLMAP's exhaustive matcher and dul's, on the features COLMAP extracted from the synthetic
// world's views.
TEST(SiftMatching, TheMatchesAreColmapsOwnOnTheSameFeatures) {
  if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  test::TempDir d;
  const auto w = test::write_colmap_world(d.path(), 8);
  const fs::path views = fs::path(d.path()) / "train/drone" / synth::world_ids(w).train[0];
  const std::string db = d.file("database.db");
  const std::map<std::string, std::string> env = {{"QT_QPA_PLATFORM", "offscreen"}};
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"colmap", "feature_extractor", "--database_path", db, "--image_path", views.string(),
            "--SiftExtraction.use_gpu", "0", "--SiftExtraction.num_threads", "2"},
           {"colmap", "exhaustive_matcher", "--database_path", db, "--SiftMatching.use_gpu", "0",
            "--SiftMatching.num_threads", "2"}}) {
    const auto r = run_subprocess(args, env, d.file(args[1] + ".log"), 300);
    ASSERT_EQ(r.exit_code, 0) << test::read_text(d.file(args[1] + ".log"));
  }
  std::map<std::pair<std::string, std::string>, std::set<Match>> colmaps, ours;
  size_t theirs_total = 0, common = 0, ours_total = 0;
  for (const auto& p : read_raw_matches(db)) {
    colmaps[{p.first, p.second}] = {p.matches.begin(), p.matches.end()};
    theirs_total += p.matches.size();
  }
  for (const auto& p : match_every_pair(read_descriptors(db))) {
    EXPECT_GE(p.matches.size(), 15u);  // as COLMAP, no pair of fewer (SiftMatching.min_num_inliers)
    ours[{p.first, p.second}] = {p.matches.begin(), p.matches.end()};
    ours_total += p.matches.size();
    for (const auto& m : p.matches) common += colmaps[{p.first, p.second}].count(m);
  }
  ASSERT_GT(theirs_total, 200u);
  std::string differ;  // the first few matches only one side has
  for (const auto& [pair, theirs] : colmaps)
    for (const auto& m : theirs)
      if (!ours[pair].count(m) && differ.size() < 400)
        differ += fmt::format("COLMAP only: {} {} {}-{}\n", pair.first, pair.second, m[0], m[1]);
  for (const auto& [pair, mine] : ours)
    for (const auto& m : mine)
      if (!colmaps[pair].count(m) && differ.size() < 800)
        differ += fmt::format("dul only: {} {} {}-{}\n", pair.first, pair.second, m[0], m[1]);
  // COLMAP searches a FLANN kd-tree for each descriptor's two nearest neighbours, and now and
  // then misses one (4 of 1,043 matches differ here); dul's are the exact rule.
  EXPECT_GT(static_cast<double>(common), 0.98 * static_cast<double>(theirs_total)) << differ;
  EXPECT_GT(static_cast<double>(common), 0.98 * static_cast<double>(ours_total)) << differ;
  // And the exact rule it is, on these real features too.
  const auto features = read_descriptors(db);
  for (size_t i = 0; i < features.size(); ++i)
    for (size_t j = i + 1; j < features.size(); ++j) {
      auto want = reference_matches(features[i], features[j]);
      if (want.size() < 15) want.clear();
      const auto& have = ours[{features[i].name, features[j].name}];
      EXPECT_EQ(have, std::set<Match>(want.begin(), want.end())) << features[i].name << " " << features[j].name;
    }
}

}  // namespace
}  // namespace dul
