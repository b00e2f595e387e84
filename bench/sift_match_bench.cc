// Matching a place's views: COLMAP's own exhaustive matcher (the baseline: its CPU matcher and
// its geometric verification) against dul's LibTorch matcher followed by COLMAP's verification
// of those matches (matches_importer), on copies of one database of the same features; then
// dul's matching alone, and its floor, the matrix products alone. Prints the verified pairs
// each way finds.
//   bench/sift_match_bench IMAGES_DIR [WORK]    (WORK default: build/sift-match-bench)
// IMAGES_DIR holds one place's views only (for a sample folder, link its NN.jpg).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "core/runtime/subprocess.h"
#include "geometry/colmap_database.h"
#include "geometry/sift_matching.h"

using namespace dul;
namespace fs = std::filesystem;

namespace {

const std::map<std::string, std::string> kEnv = {{"QT_QPA_PLATFORM", "offscreen"}};

void colmap(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {"colmap"};
  argv.insert(argv.end(), args.begin(), args.end());
  const SubprocessResult r = run_subprocess(argv, kEnv, log, 3600);
  if (r.exit_code != 0) throw std::runtime_error("colmap " + args[0] + " failed, see " + log);
}

// A fresh copy of the features-only database.
std::string fresh_copy(const fs::path& work, const std::string& name) {
  const fs::path db = work / (name + ".db");
  fs::remove(db);
  fs::copy_file(work / "features.db", db);
  return db.string();
}

int verified_pairs(const std::string& db) {
  int n = 0;
  for (const auto& p : read_verified_pairs(db)) n += p.inliers >= 15;
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: sift_match_bench IMAGES_DIR [WORK]\n");
    return 2;
  }
  const int threads = bench::setup_threads();
  const fs::path images = argv[1];
  const fs::path work = fs::absolute(argc > 2 ? argv[2] : "build/sift-match-bench");
  fs::create_directories(work);
  fs::remove(work / "features.db");
  colmap({"feature_extractor", "--database_path", (work / "features.db").string(), "--image_path", images.string(),
          "--ImageReader.camera_model", "SIMPLE_RADIAL", "--ImageReader.single_camera", "1", "--SiftExtraction.use_gpu",
          "0"},
         (work / "features.log").string());
  const auto views = read_descriptors((work / "features.db").string());
  int64_t descriptors = 0;
  for (const auto& v : views) descriptors += v.rows;
  fmt::print("{} views, {} descriptors, {} threads\n", views.size(), descriptors, threads);

  const std::string n = std::to_string(threads);
  std::string colmap_db, dul_db;
  const auto base = bench::measure(
      [&] {
        colmap_db = fresh_copy(work, "colmap");
        colmap({"exhaustive_matcher", "--database_path", colmap_db, "--SiftMatching.use_gpu", "0",
                "--SiftMatching.num_threads", n},
               (work / "exhaustive_matcher.log").string());
      },
      0, 1, false);
  bench::report("COLMAP exhaustive_matcher (match + verify)", base, nullptr,
                fmt::format("{} verified pairs", verified_pairs(colmap_db)));
  const auto ours = bench::measure(
      [&] {
        dul_db = fresh_copy(work, "dul");
        write_match_list((work / "raw_matches.txt").string(), match_every_pair(read_descriptors(dul_db)));
        colmap({"matches_importer", "--database_path", dul_db, "--match_list_path", (work / "raw_matches.txt").string(),
                "--match_type", "raw", "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads", n},
               (work / "matches_importer.log").string());
      },
      0, 1, false);
  bench::report("dul match_every_pair + COLMAP verify", ours, &base,
                fmt::format("{} verified pairs", verified_pairs(dul_db)));
  const auto matching = bench::measure([&] { match_every_pair(views); }, 0, 3, false);
  bench::report("  of which dul's matching", matching, &base);
  // The block of products each step writes and both ways read (SiftMatchRule::block_bytes).
  for (const int64_t mb : {2, 8, 128}) {
    SiftMatchRule rule;
    rule.block_bytes = mb << 20;
    const auto m = bench::measure([&] { match_every_pair(views, rule); }, 0, 3, false);
    bench::report(fmt::format("    in blocks of {} MB", mb), m, &matching);
  }
  // The floor: every pair's products, in the matcher's blocks (rows of the later view against
  // all of the earlier one's).
  std::vector<at::Tensor> desc;
  desc.reserve(views.size());
  for (const auto& v : views)
    desc.push_back(
        torch::from_blob(const_cast<uint8_t*>(v.data.data()), {v.rows, 128}, torch::kUInt8).to(torch::kFloat));
  const int64_t block = SiftMatchRule{}.block_bytes / 4;
  at::Tensor buf = torch::empty({block});
  const auto floor = bench::measure(
      [&] {
        for (size_t i = 0; i + 1 < desc.size(); ++i)
          for (size_t j = i + 1; j < desc.size(); ++j) {
            if (desc[i].size(0) == 0 || desc[j].size(0) == 0) continue;  // a view of no features
            const int64_t step = std::max<int64_t>(1, block / desc[i].size(0));
            for (int64_t r0 = 0; r0 < desc[j].size(0); r0 += step) {
              const int64_t rows = std::min(step, desc[j].size(0) - r0);
              at::Tensor out = buf.narrow(0, 0, rows * desc[i].size(0)).view({rows, desc[i].size(0)});
              at::mm_out(out, desc[j].narrow(0, r0, rows), desc[i].t());
            }
          }
      },
      0, 3, false);
  bench::report("  the matrix products alone", floor, &base);
  return 0;
}
