// dul sweep (variants trained and evaluated, finished ones skipped, table, CSV and chart), dul
// demo on the tiny world (every stage, the baselines, the per-place stage-1 table), the
// text-prompt ablation, and every shipped config and sweep file resolving.
#include <gtest/gtest.h>

#include <filesystem>

#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/config/loader.h"
#include "core/io/tensor_io.h"
#include "datasets/sample_reader.h"
#include "datasets/synthetic/world.h"
#include "experiments/experiment_config.h"
#include "experiments/sweep.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using test::run_dul;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The demo's training config on the tiny synthetic world, a few steps.
const char* kQuick =
    "overrides: [train.max_steps=2, train.epochs=1, 'train.loader.batch_size=4', 'hooks=[lr_schedule, checkpoint]', "
    "vae_pretrain.steps=2, vae_pretrain.batch_size=2, vae_pretrain.scale_samples=4, prompt_encoder_pretrain.steps=2, "
    "prompt_encoder_pretrain.batch_size=2]\n";

TEST(Sweep, TrainsEachVariantTabulatesAndSkipsFinishedOnes) {
  test::TempDir d;
  test::write_text(d.file("ablation.yaml"),
                   std::string("name: tiny_ablation\n"
                               "config: builtin:configs/demo/train.yaml\n"
                               "synthetic_world: builtin:configs/synth/tiny.yaml\n"
                               "output_dir: ") +
                       d.file("sweeps") + "\n" + kQuick +
                       "variants:\n"
                       "  - {name: full, note: the method}\n"
                       "  - {name: no_wavelet, overrides: [losses.swt=none], note: without L_swt}\n"
                       "  - {name: perspective_only, overrides: [render._delete_=true, render.type=perspective], note: "
                       "perspective prompts}\n");
  auto r = run_dul({"sweep", d.file("ablation.yaml")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string out = d.file("sweeps/tiny_ablation");
  const std::string md = test::read_text(out + "/results.md");
  for (const char* v : {"| full |", "| no_wavelet |", "| perspective_only |", "without L_swt"})
    EXPECT_TRUE(contains(md, v)) << v << "\n" << md;
  EXPECT_TRUE(contains(md, "| Method | D->S R@1 | D->S AP | S->D R@1 | S->D AP |"));
  const std::string csv = test::read_text(out + "/results.csv");
  EXPECT_TRUE(contains(csv, "variant,set,direction,R@1,R@5,R@10,AP\n"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 3 * 2);
  const cv::Mat chart = cv::imread(out + "/chart.png");
  EXPECT_FALSE(chart.empty());
  // The perspective variant has its own prompts; the others share theirs.
  int prompt_dirs = 0;
  for (const auto& e : fs::directory_iterator(out + "/data"))
    if (e.path().filename().string().rfind("prompts-", 0) == 0) ++prompt_dirs;
  EXPECT_EQ(prompt_dirs, 2);
  // One VAE stand-in, shared by the variants.
  int vae_dirs = 0;
  for (const auto& e : fs::directory_iterator(out + "/data"))
    if (e.path().filename().string().rfind("vae-", 0) == 0 && fs::exists(e.path() / "vae.safetensors")) ++vae_dirs;
  EXPECT_EQ(vae_dirs, 1);
  // The metrics of a variant are those of its checkpoint.
  const auto j = nlohmann::json::parse(test::read_text(out + "/variants/full/metrics.json"));
  auto e = run_dul({"eval", "--checkpoint", j["run"].get<std::string>(), "--no-report", "--json", d.file("e.json")});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NEAR(nlohmann::json::parse(test::read_text(d.file("e.json")))["drone_to_satellite"]["R@1"].get<double>(),
              j["metrics"]["drone->satellite/R@1"].get<double>(), 1e-9);

  // A rerun trains nothing and writes the same table.
  auto again = run_dul({"sweep", d.file("ablation.yaml")});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(contains(again.err, "variant full is finished, skipped")) << again.err;
  EXPECT_FALSE(contains(again.err, "train ")) << again.err;
  EXPECT_EQ(test::read_text(out + "/results.md"), md);
}

TEST(Sweep, BadFilesAreErrorsNamingFileAndKey) {
  test::TempDir d;
  test::write_text(d.file("s.yaml"),
                   "name: x\nconfig: builtin:configs/demo/train.yaml\nvariants:\n  - {name: a, overides: []}\n");
  auto r = run_dul({"sweep", d.file("s.yaml")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, d.file("s.yaml") + ":4:")) << r.err;
  EXPECT_TRUE(contains(r.err, "unknown key 'variants.0.overides'")) << r.err;
  test::write_text(d.file("t.yaml"),
                   "name: x\nconfig: builtin:configs/demo/train.yaml\nvariants: [{name: a}, {name: a}]\n");
  auto t = run_dul({"sweep", d.file("t.yaml")});
  EXPECT_EQ(t.exit_code, 1);
  EXPECT_TRUE(contains(t.err, "'a' appears twice")) << t.err;
  EXPECT_EQ(run_dul({"sweep", d.file("t.yaml"), "--only", "b"}).exit_code, 1);
}

TEST(Demo, RunsEveryStageAndSetsTheModelBesideTheBaselines) {
  test::TempDir d;
  const std::vector<std::string> quick = {"train.max_steps=3",
                                          "train.loader.batch_size=4",
                                          "vae_pretrain.steps=3",
                                          "vae_pretrain.batch_size=2",
                                          "vae_pretrain.scale_samples=4",
                                          "prompt_encoder_pretrain.steps=2",
                                          "prompt_encoder_pretrain.batch_size=2"};
  std::vector<std::string> args = {"demo", "--out", d.file("demo"), "--synth", "builtin:configs/synth/tiny.yaml"};
  args.insert(args.end(), quick.begin(), quick.end());
  auto r = run_dul(args);
  // 0 when the model beats every baseline, 3 when not: three steps decide nothing here.
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  // Stage 1's own output against the satellite (the prompt rows) stands beside the UAV baselines.
  // Stage 1's prompt lies in a reconstruction's own frame: every row that compares it with the
  // satellite meets it at the best of the config's 24 turns.
  const std::vector<std::string> rows = {
      "dul (trained, tiny; satellite at the best of 24 turns)",
      "visual prompt, raw-pixel cosine (8 px), best of 24 turns and mirrors",
      "visual prompt, raw-pixel cosine (16 px), best of 24 turns and mirrors",
      "visual prompt, mean-centred raw-pixel cosine (8 px), best of 24 turns and mirrors",
      "visual prompt, raw-pixel cosine (8 px), each view minus its mean, best of 24 turns and mirrors",
      "visual prompt, VAE latent, satellite at the best of 24 turns",
      "prompt encoder alone (its pre-training probe), satellite at the best of 24 turns",
      "untrained model",
      "VAE latents of the UAV image",
      "UAV image, raw-pixel cosine (32 px)",
      "contrastive retrieval model (Sample4Geo's recipe, ResNet-18, UAV image <-> satellite)"};
  for (const auto& m : rows) EXPECT_TRUE(contains(r.out, "| " + m + " |")) << m << "\n" << r.out;
  EXPECT_TRUE(contains(r.out, "R@1 over the best baseline"));
  const std::string stage1 = test::read_text(d.file("demo/stage1.md"));
  EXPECT_TRUE(contains(stage1, "| Place | Geometry | Path | turn (deg) | scale |"));
  EXPECT_TRUE(contains(stage1, "known cameras as a reconstruction gives them | ortho_layered"));
  const auto j = nlohmann::json::parse(test::read_text(d.file("demo/results.json")));
  EXPECT_EQ(j["methods"].size(), rows.size());
  // Places per stage-1 path, over every prompt on disk.
  int places = 0;
  for (const auto& [path, n] : j["stage1"]["places"].items()) places += n.get<int>();
  EXPECT_EQ(places, 9) << j["stage1"].dump();  // the tiny world: 4 training, 3 test, 2 distractor places
  for (const char* a : {"dul, prompt blanked", "dul, priors absent", "dul, UAV image blanked"})
    EXPECT_TRUE(j["diagnostics"].contains(a)) << a;
  // The other stage-1 conditions are reported, not counted: the world's own frame and the flight log.
  EXPECT_EQ(j["other_conditions"].size(), 4u) << j["other_conditions"].dump();
  EXPECT_TRUE(
      j["other_conditions"].contains("dul, prompts in the world's own frame (upper bound), satellite as it is"));
  EXPECT_EQ(j["stage1"]["frames"].size(), 9u);
  EXPECT_EQ(j["beats_baselines"].get<bool>(), r.exit_code == 0);
  EXPECT_TRUE(fs::exists(d.file("demo/report/report.html")));
  // The VAE stand-in was trained first, and the run's config points at it.
  EXPECT_TRUE(contains(r.err, "vae pre-training: 3 steps")) << r.err;
  const std::string run_config = test::read_text(j["run"].get<std::string>() + "/config.yaml");
  EXPECT_TRUE(contains(run_config, d.file("demo/vae/vae.safetensors"))) << run_config;
  EXPECT_TRUE(contains(run_config, d.file("demo/prompt_encoder/prompt_encoder.safetensors"))) << run_config;
  // A rerun keeps the world, the priors, the prompts, the VAE and the finished run.
  auto again = run_dul(args);
  EXPECT_EQ(again.exit_code, r.exit_code) << again.err;
  EXPECT_TRUE(contains(again.err, "exists, kept")) << again.err;
  EXPECT_TRUE(contains(again.err, "already done")) << again.err;
  EXPECT_TRUE(contains(again.err, "the pre-trained stand-in")) << again.err;
  EXPECT_FALSE(contains(again.err, "vae pre-training:")) << again.err;
  EXPECT_FALSE(contains(again.err, "prompt encoder pre-training:")) << again.err;
}

// One token tensor per place: the ablation trains and evaluates on them; a missing place is
// an error naming the file and the key.
TEST(TextPrompt, TokensPerPlaceReplaceTheVisualPrompt) {
  test::TempDir d;
  const test::TinyWorld& w = test::tiny_world();
  NamedTensors tokens;
  torch::manual_seed(5);
  std::vector<std::string> places;
  for (const auto& split : {"train/drone", "test/query_drone", "test/gallery_drone"})
    for (const auto& e : fs::directory_iterator(w.root + "/" + split)) places.push_back(e.path().filename().string());
  std::sort(places.begin(), places.end());
  places.erase(std::unique(places.begin(), places.end()), places.end());
  for (const auto& p : places) tokens.emplace_back(p, torch::randn({77, 64}));
  save_safetensors(d.file("tokens.safetensors"), tokens);
  test::write_text(d.file("train.yaml"), test::tiny_train_config(d.file("runs")));
  auto r =
      run_dul({"train", d.file("train.yaml"), "train.epochs=1", "data.text_prompts=" + d.file("tokens.safetensors"),
               "data.prompts_root=", "model.text_prompt=text_prompt"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "text_prompt")) << r.err;  // in the parameter table
  std::string run;
  for (const auto& e : fs::directory_iterator(d.file("runs/t"))) run = e.path().string();
  auto e = run_dul({"eval", "--checkpoint", run, "--no-report"});
  ASSERT_EQ(e.exit_code, 0) << e.err;

  const std::string missing = fs::directory_iterator(w.root + "/test/query_drone")->path().filename().string();
  NamedTensors partial;
  for (const auto& [name, t] : tokens)
    if (name != missing) partial.emplace_back(name, t);
  save_safetensors(d.file("partial.safetensors"), partial);
  auto bad =
      run_dul({"eval", "--checkpoint", run, "--no-report", "data.text_prompts=" + d.file("partial.safetensors")});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_TRUE(contains(bad.err, d.file("partial.safetensors") + ": no text tokens named '" + missing + "'")) << bad.err;
  auto shape = run_dul({"eval", "--checkpoint", run, "--no-report", "model.text_prompt.tokens=10"});
  EXPECT_EQ(shape.exit_code, 1);
  EXPECT_TRUE(contains(shape.err, "text_prompt: expected tokens of shape [B, 10, 64]")) << shape.err;
}

// Every shipped experiment config resolves with its _base_ chain, each synth preset parses,
// and every sweep file names variants whose configs resolve.
TEST(ShippedConfigs, EveryConfigAndSweepResolves) {
  int configs = 0, sweeps = 0;
  for (const auto& e : fs::recursive_directory_iterator(test::source_path("configs"))) {
    if (e.path().extension() != ".yaml") continue;
    const std::string p = e.path().string();
    if (contains(p, "/configs/synth/")) {
      EXPECT_NO_THROW(parse_options<synth::SynthOptions>(load_config(p), "")) << p;
      continue;
    }
    EXPECT_NO_THROW(resolve_experiment(p, {})) << p;
    ++configs;
  }
  for (const auto& e : fs::directory_iterator(test::source_path("experiments"))) {
    if (e.path().extension() != ".yaml") continue;
    const std::string p = e.path().string();
    const SweepOptions s = parse_options<SweepOptions>(load_config(p), "");
    for (const auto& v : s.variants) {
      const std::string cfg = v.config.empty() ? s.config : v.config;
      const std::string path =
          cfg.rfind("builtin:", 0) == 0 ? cfg : (e.path().parent_path() / cfg).lexically_normal().string();
      std::vector<std::string> ov = s.overrides;
      ov.insert(ov.end(), v.overrides.begin(), v.overrides.end());
      EXPECT_NO_THROW(resolve_experiment(path, ov)) << p << ": " << v.name;
    }
    ++sweeps;
  }
  EXPECT_GE(configs, 11);
  EXPECT_GE(sweeps, 2);
}

}  // namespace
}  // namespace dul
