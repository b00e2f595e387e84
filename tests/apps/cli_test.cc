// Smoke tests of the dul executable itself: what a user types, what they read.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include "core/formats/npy.h"
#include "core/io/tensor_io.h"
#include "tests/test_util.h"

namespace dul {
namespace {

using test::run_dul;
using test::TempDir;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Every command an apps/cmd_*.h declares, found in the sources as a new maintainer adds one: the
// help lists it (dul-lite's), and each answers its own --help (from whichever executable runs it).
TEST(Cli, HelpListsEveryDeclaredCommand) {
  const std::regex declared(R"re(CommandDeclaration\s+\w+\(\s*\{\s*"([\w-]+)")re");
  std::vector<std::string> commands;
  for (const auto& e : std::filesystem::directory_iterator(test::source_path("apps"))) {
    const std::string name = e.path().filename().string();
    if (name.rfind("cmd_", 0) != 0 || e.path().extension() != ".h") continue;
    const std::string text = test::read_text(e.path().string());
    for (std::sregex_iterator m(text.begin(), text.end(), declared), end; m != end; ++m) commands.push_back((*m)[1]);
  }
  ASSERT_GE(commands.size(), 16u);
  auto r = run_dul({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const std::string& c : commands) {
    EXPECT_TRUE(contains(r.out, "  " + c + " ")) << c;
    const auto sub = run_dul({c, "--help"});
    EXPECT_EQ(sub.exit_code, 0) << c << ": " << sub.err;
  }
}

TEST(Cli, UnknownSubcommandIsAUsageError) {
  EXPECT_EQ(run_dul({"frobnicate"}).exit_code, 2);
  EXPECT_EQ(run_dul({"train"}).exit_code, 2);  // its config is required
  EXPECT_EQ(run_dul({"--help"}).exit_code, 0);
}

// Every plugin the sources register must survive linking; the names come from the sources.
TEST(Cli, PluginsListsEveryNameTheSourcesRegister) {
  const auto expected = test::registrations_in_sources();
  ASSERT_GE(expected.size(), 9u);  // the nine families
  for (const auto& [family, names] : expected) {
    auto r = run_dul({"plugins", "--family", family, "--names"});
    ASSERT_EQ(r.exit_code, 0) << family << ": " << r.err;
    std::string want;
    for (const auto& n : names) want += n + "\n";  // sorted, as the registry lists them
    EXPECT_EQ(r.out, want) << family;
  }
  auto all = run_dul({"plugins"});
  EXPECT_EQ(all.exit_code, 0);
  for (const char* fam : {"module", "loss", "dataset", "renderer", "prior", "optimizer", "scheduler", "hook", "metric"})
    EXPECT_TRUE(contains(all.out, std::string(fam) + " (")) << fam;
  EXPECT_TRUE(contains(all.out, "AdamW: Adam with decoupled weight decay"));
  auto bad = run_dul({"plugins", "--family", "optimiser"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_TRUE(contains(bad.err, "unknown plugin family 'optimiser'"));
}

TEST(Cli, ConfigPrintsTheResolvedConfig) {
  auto r = run_dul({"config", test::source_path("configs/base.yaml"), "optim.lr=3e-4", "run.seed=7"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "lr: 0.0003"));
  EXPECT_TRUE(contains(r.out, "seed: 7"));
  EXPECT_TRUE(contains(r.out, "betas: [0.9, 0.999]"));
}

TEST(Cli, ConfigWithAMisspelledKeyFailsNamingFileLineAndKey) {
  TempDir d;
  std::string text = test::read_text(test::source_path("configs/base.yaml"));
  auto pos = text.find("  warmup_steps:");
  text.replace(pos, 15, "  warmup_stpes:");
  test::write_text(d.file("base.yaml"), text);
  int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  auto r = run_dul({"config", d.file("base.yaml")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(
      contains(r.err, d.file("base.yaml") + ":" + std::to_string(line) + ":3: unknown key 'sched.warmup_stpes'"))
      << r.err;
  EXPECT_TRUE(contains(r.err, "did you mean 'warmup_steps'?")) << r.err;
}

TEST(Cli, ConfigOverrideOfAMissingKeyFails) {
  auto r = run_dul({"config", test::source_path("configs/base.yaml"), "no.such.key=1"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "command line (no.such.key=1): unknown key 'no'")) << r.err;
  auto t = run_dul({"config", test::source_path("configs/base.yaml"), "run.threads=many"});
  EXPECT_EQ(t.exit_code, 1);
  EXPECT_TRUE(contains(t.err, "run.threads: expected an integer, found 'many'")) << t.err;
}

TEST(Cli, ConfigSchemaDocumentsEachKey) {
  auto r = run_dul({"config", "--schema", "optimizer/adamw"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "weight_decay"));
  EXPECT_TRUE(contains(r.out, "0.01"));
  EXPECT_TRUE(contains(r.out, "decoupled"));
  auto root = run_dul({"config", "--schema", "root"});
  EXPECT_TRUE(contains(root.out, "run.seed"));
  EXPECT_TRUE(contains(root.out, "optim.lr"));
  EXPECT_EQ(run_dul({"config", "--schema", "optimizer/nadam"}).exit_code, 1);
}

TEST(Cli, WeightsInspectAndDiff) {
  TempDir d;
  save_safetensors(d.file("a.safetensors"),
                   {{"enc.weight", torch::zeros({4, 3, 3, 3})}, {"enc.bias", torch::zeros({4})}});
  save_safetensors(d.file("b.safetensors"),
                   {{"enc.weight", torch::zeros({4, 3, 1, 1})}, {"head.bias", torch::zeros({2}, torch::kFloat16)}});
  auto r = run_dul({"weights", "inspect", d.file("a.safetensors")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "enc.weight"));
  EXPECT_TRUE(contains(r.out, "[4, 3, 3, 3]"));
  EXPECT_TRUE(contains(r.out, "2 tensors, 112 parameters"));
  auto df = run_dul({"weights", "diff", d.file("a.safetensors"), d.file("b.safetensors")});
  EXPECT_EQ(df.exit_code, 1);
  EXPECT_TRUE(contains(df.out, "only in A: enc.bias"));
  EXPECT_TRUE(contains(df.out, "only in B: head.bias"));
  EXPECT_TRUE(contains(df.out, "mismatch:  enc.weight"));
  EXPECT_EQ(run_dul({"weights", "diff", d.file("a.safetensors"), d.file("a.safetensors")}).exit_code, 0);

  test::write_bytes(d.file("bad.safetensors"), std::string("\x10\0\0\0\0\0\0\0{\"a\":", 13));
  auto bad = run_dul({"weights", "inspect", d.file("bad.safetensors")});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_TRUE(contains(bad.err, d.file("bad.safetensors") + ": header length 16 runs past the end")) << bad.err;
}

TEST(Cli, SweepNeedsItsFile) {
  auto r = run_dul({"sweep"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, "sweep is required")) << r.err;
}

// docs/config-reference.md is what the schemas print (scripts/gen-config-reference.sh).
TEST(Cli, ConfigReferenceIsCurrent) {
  auto r = run_dul({"config", "--schema", "all", "--markdown"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string committed = test::read_text(test::source_path("docs/config-reference.md"));
  size_t at = 0;
  while (at < r.out.size() && at < committed.size() && r.out[at] == committed[at]) ++at;
  EXPECT_TRUE(r.out == committed) << "first difference at byte " << at << ": " << r.out.substr(at, 80)
                                  << "docs/config-reference.md is stale: run scripts/gen-config-reference.sh";
  for (const char* k : {"## Family `loss`", "### module/text_prompt", "`val_places`", "### hook/validation"})
    EXPECT_TRUE(contains(r.out, k)) << k;
}

}  // namespace
}  // namespace dul

namespace dul {
namespace {

TEST(Cli, SynthThenDataCheckBothFormats) {
  for (const std::string format : {"university1652", "sues200"}) {
    test::TempDir d;
    auto s = run_dul({"synth", "--preset", "tiny", "--format", format, "--out", d.path()});
    ASSERT_EQ(s.exit_code, 0) << s.err;
    EXPECT_TRUE(contains(s.out, "wrote")) << s.out;
    auto c = run_dul({"data", "check", "--root", d.path(), "--format", format});
    ASSERT_EQ(c.exit_code, 0) << c.out << c.err;
    EXPECT_TRUE(contains(c.out, "0 bad")) << c.out;
    if (format == "university1652") {
      EXPECT_TRUE(contains(c.out, "train    drone                     -       24        4")) << c.out;
      EXPECT_TRUE(contains(c.out, "test     gallery_satellite         -        5        5")) << c.out;
    } else {
      EXPECT_TRUE(contains(c.out, "test     gallery_satellite       300        6        6")) << c.out;
    }
  }
}

TEST(Cli, DataCheckNamesACorruptFile) {
  test::TempDir d;
  ASSERT_EQ(run_dul({"synth", "--preset", "tiny", "--out", d.path()}).exit_code, 0);
  std::string victim;
  for (const auto& e : std::filesystem::recursive_directory_iterator(d.path() + "/test/query_drone"))
    if (e.is_regular_file()) victim = e.path().string();
  ASSERT_FALSE(victim.empty());
  // Truncate in place (the synthetic tree hard-links query and gallery copies).
  std::string bytes = test::read_text(victim);
  std::filesystem::remove(victim);
  test::write_bytes(victim, bytes.substr(0, bytes.size() / 3));
  auto c = run_dul({"data", "check", "--root", d.path()});
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_TRUE(contains(c.out, "bad: " + victim + ": truncated JPEG")) << c.out;
}

}  // namespace
}  // namespace dul

namespace dul {
namespace {

TEST(Cli, RenderOnePlaceWritesTheOrthophotoAndItsSidecar) {
  test::TempDir d;
  ASSERT_EQ(run_dul({"synth", "--preset", "tiny", "--out", d.file("w")}).exit_code, 0);
  std::string id;
  for (const auto& e : std::filesystem::directory_iterator(d.file("w/train/drone"))) id = e.path().filename().string();
  auto r = run_dul({"render", "--images", d.file("w/train/drone/" + id), "--poses",
                    d.file("w/synthetic/" + id + "/sparse"), "--depth", d.file("w/synthetic/" + id + "/depth"),
                    "--depth-scale", "0.01", "--out", d.file("p/" + id + ".png")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "path ortho_layered")) << r.out;
  EXPECT_TRUE(std::filesystem::exists(d.file("p/" + id + ".png")));
  EXPECT_TRUE(contains(test::read_text(d.file("p/" + id + ".json")), "\"path\": \"ortho_layered\""));
}

TEST(Cli, RenderDatasetIsResumableAndShardable) {
  test::TempDir d;
  ASSERT_EQ(run_dul({"synth", "--preset", "tiny", "--out", d.file("w")}).exit_code, 0);
  auto half = run_dul({"render-dataset", "--dataset", d.file("w"), "--out", d.file("p"), "--shard", "0/2"});
  ASSERT_EQ(half.exit_code, 0) << half.err;
  EXPECT_TRUE(contains(half.out, "5 places: 5 rendered, 0 already done, 0 failed")) << half.out;
  auto all = run_dul({"render-dataset", "--dataset", d.file("w"), "--out", d.file("p"), "--jobs", "2"});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_TRUE(contains(all.out, "9 places: 4 rendered, 5 already done, 0 failed")) << all.out;
  EXPECT_TRUE(contains(all.out, "path ortho_layered")) << all.out;
  auto again = run_dul({"render-dataset", "--dataset", d.file("w"), "--out", d.file("p")});
  EXPECT_TRUE(contains(again.out, "9 places: 0 rendered, 9 already done")) << again.out;
  EXPECT_TRUE(std::filesystem::exists(d.file("p/harmonization.json")));
  // SUES-200: one prompt per place and altitude.
  ASSERT_EQ(run_dul({"synth", "--preset", "tiny", "--format", "sues200", "--out", d.file("s")}).exit_code, 0);
  auto s = run_dul(
      {"render-dataset", "--dataset", d.file("s"), "--format", "sues200", "--out", d.file("sp"), "--jobs", "2"});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_TRUE(contains(s.out, "24 places: 24 rendered")) << s.out;
  EXPECT_TRUE(std::filesystem::exists(d.file("sp/300/0001.png")));
}

}  // namespace
}  // namespace dul

namespace dul {
namespace {

int count_files(const std::string& dir, const std::string& suffix) {
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string p = e.path().string();
    n += e.is_regular_file() && p.size() > suffix.size() &&
         p.compare(p.size() - suffix.size(), suffix.size(), suffix) == 0;
  }
  return n;
}

TEST(Cli, PriorsOnASyntheticTreeWriteAllThreeMapsAndResume) {
  test::TempDir d;
  ASSERT_EQ(run_dul({"synth", "--preset", "tiny", "--out", d.file("w")}).exit_code, 0);
  auto r = run_dul({"priors", "--dataset", d.file("w"), "--out", d.file("p")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "72 images: 54 computed, 18 linked")) << r.out;
  for (const char* kind : {".edge.png", ".semantic.png", ".depth.png"})
    EXPECT_EQ(count_files(d.file("p"), kind), 72) << kind;
  auto again = run_dul({"priors", "--dataset", d.file("w"), "--out", d.file("p")});
  EXPECT_TRUE(contains(again.out, "72 images: 0 computed, 0 linked (identical files), 72 already done")) << again.out;
  auto gt = run_dul({"priors", "--dataset", d.file("w"), "--out", d.file("g"), "priors.semantic=ground_truth",
                     "priors.depth=ground_truth"});
  ASSERT_EQ(gt.exit_code, 0) << gt.err;
  EXPECT_EQ(count_files(d.file("g"), ".depth.json"), 72);
}

TEST(Cli, PriorsOnTheRealSampleImages) {
  const std::string shared = test::shared_dir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data not present";
  test::TempDir d;
  auto r = run_dul({"priors", "--images", shared + "/data/university1652-4k-sample/02", "--out", d.file("p")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* kind : {".edge.png", ".semantic.png", ".depth.png"})
    EXPECT_EQ(count_files(d.file("p"), kind), 20) << kind;
  EXPECT_TRUE(std::filesystem::exists(d.file("p/07.semantic.png")));
  auto again = run_dul({"priors", "--images", shared + "/data/university1652-4k-sample/02", "--out", d.file("p")});
  EXPECT_TRUE(contains(again.out, "0 computed")) << again.out;
}

}  // namespace
}  // namespace dul

namespace dul {
namespace {

TEST(Cli, EvalDescriptorsPrintsTheMetricsAndWritesJson) {
  test::TempDir d;
  // 3 query places, one distractor place (label 9) in the gallery, scores on a line: query i of
  // place p is closest to its own gallery item; the second query of place 2 ranks it third.
  const std::vector<float> q = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0.3f, 0.7f, 0.5f};
  const std::vector<float> g = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0.7f, 0.7f, 0};
  const std::vector<int64_t> ql = {0, 1, 2, 2}, gl = {0, 1, 2, 9};
  write_npy_f32(d.file("q.npy"), q.data(), {4, 3});
  write_npy_f32(d.file("g.npy"), g.data(), {4, 3});
  write_npy_i64(d.file("ql.npy"), ql.data(), {4});
  test::write_text(d.file("gl.txt"), "0\n1\n2\n9\n");
  const std::vector<std::string> files = {"eval-descriptors", "--query",          d.file("q.npy"),
                                          "--query-labels",   d.file("ql.npy"),   "--gallery",
                                          d.file("g.npy"),    "--gallery-labels", d.file("gl.txt")};
  auto args = files;
  for (const char* a : {"--json", "", "--threads", "2"}) args.push_back(a);
  args[args.size() - 3] = d.file("m.json");
  auto r = run_dul(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "protocol official")) << r.out;
  // The last query ranks: distractor 9 (0.78), place 1 (0.77), place 2 (0.55): its positive is third.
  EXPECT_TRUE(contains(r.out, "   75.00   100.00   100.00    75.00    79.17")) << r.out;
  const auto j = nlohmann::json::parse(test::read_text(d.file("m.json")));
  EXPECT_DOUBLE_EQ(j["R@1"].get<double>(), 75.0);
  EXPECT_DOUBLE_EQ(j["R@5"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["R@10"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["R@top1"].get<double>(), 75.0);
  EXPECT_NEAR(j["AP"].get<double>(), 100 * (3 + 1.0 / 6) / 4, 1e-9);
  EXPECT_EQ(j["protocol"], "official");
  EXPECT_EQ(j["queries"], 4);
  EXPECT_EQ(j["gallery"], 4);
  EXPECT_EQ(j["top1_index"], 0);
  EXPECT_TRUE(j.contains("timings_s"));

  // sample4geo: the distractor is junk, so the last query's positive is second.
  auto s = files;
  for (const char* a : {"--protocol", "sample4geo", "--json"}) s.push_back(a);
  s.push_back(d.file("s.json"));
  auto sr = run_dul(s);
  ASSERT_EQ(sr.exit_code, 0) << sr.err;
  const auto sj = nlohmann::json::parse(test::read_text(d.file("s.json")));
  EXPECT_EQ(sj["protocol"], "sample4geo");
  EXPECT_EQ(sj["gallery_junk"], 1);
  EXPECT_NEAR(sj["AP"].get<double>(), 100 * (3 + 0.25) / 4, 1e-9);

  // Errors name the file.
  test::write_text(d.file("short.txt"), "0\n1\n2\n");
  auto bad = files;
  bad[8] = d.file("short.txt");
  auto br = run_dul(bad);
  EXPECT_EQ(br.exit_code, 1);
  EXPECT_TRUE(contains(br.err, d.file("short.txt") + ": 3 labels for the 4 descriptors of " + d.file("g.npy")))
      << br.err;
  std::vector<float> nan = g;
  nan[7] = std::nanf("");
  write_npy_f32(d.file("nan.npy"), nan.data(), {4, 3});
  auto nr = files;
  nr[6] = d.file("nan.npy");
  auto nres = run_dul(nr);
  EXPECT_EQ(nres.exit_code, 1);
  EXPECT_TRUE(contains(nres.err, d.file("nan.npy") + ": descriptor row 2 holds a NaN")) << nres.err;
  write_npy_f32(d.file("wide.npy"), q.data(), {3, 4});
  auto wr = files;
  wr[6] = d.file("wide.npy");
  auto wres = run_dul(wr);
  EXPECT_EQ(wres.exit_code, 1);
  EXPECT_TRUE(contains(wres.err, d.file("q.npy") + " holds 3-dimensional descriptors but " + d.file("wide.npy")))
      << wres.err;
  auto ub = files;
  ub.push_back("--backend");
  ub.push_back("faiss_flatt");
  EXPECT_NE(run_dul(ub).exit_code, 0);
}

}  // namespace
}  // namespace dul
