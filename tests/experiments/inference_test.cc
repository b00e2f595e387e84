// From a trained checkpoint to numbers: dul eval, dul descriptors + eval-descriptors, dul
// export bundles (C++ and Python), dul select-t and the visual report, on the tiny world with one
// training place held out for validation.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/registry/build_context.h"
#include "core/train/checkpoint.h"
#include "experiments/bundle.h"
#include "experiments/inference.h"
#include "retrieval/dataset_eval.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using test::run_dul;

// A short run with one held-out place, validated every epoch; returns the run folder.
std::string train_run(const test::TempDir& d) {
  test::write_text(d.file("train.yaml"), test::tiny_train_config(d.file("runs")));
  auto r =
      run_dul({"train", d.file("train.yaml"), "data.val_places=1", "train.epochs=2",
               "hooks=[lr_schedule, {type: checkpoint, every_epochs: 1}, {type: logger, every_steps: 1}, validation]"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string runs = d.file("runs/t");
  EXPECT_TRUE(fs::is_directory(runs));
  return fs::directory_iterator(runs)->path().string();
}

void edit_json(const std::string& path, const std::string& key, const nlohmann::json& value) {
  nlohmann::json j;
  std::ifstream(path) >> j;
  j[key] = value;
  test::write_text(path, j.dump(2));
}

nlohmann::json last_validation(const std::string& run) {
  std::ifstream in(run + "/metrics.jsonl");
  std::string line;
  nlohmann::json v;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    if (j.contains("validation")) v = j["validation"];
  }
  return v;
}

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(test::read_text(path)); }

std::shared_ptr<CrossViewDataset> dataset(const ExperimentConfig& cfg) {
  BuildContext ctx;
  return build_component<DatasetFamily>(cfg.data, ctx);
}

TEST(Inference, ACheckpointScoresAsInTrainingAndItsDescriptorFilesAgree) {
  test::TempDir d;
  const std::string run = train_run(d);
  const nlohmann::json val = last_validation(run);
  ASSERT_TRUE(val.contains("val/drone->satellite/R@1")) << val.dump();

  // The trainable tensors of the checkpoint and the seeded frozen parts rebuild the same model.
  const ResolvedConfig rc = resolve_experiment(config_of_checkpoint(run), {});
  DiffusionUavLoc model = load_trained_model(rc.config, run);
  auto data = dataset(rc.config);
  ASSERT_EQ(data->validation_sets().size(), 1u);
  const auto m = evaluate_model(model, *data, data->validation_sets(), rc.config.eval).flat();
  for (const char* k : {"drone->satellite/R@1", "drone->satellite/AP", "satellite->drone/R@1", "satellite->drone/AP"})
    EXPECT_NEAR(m.at(std::string("val/") + k), val.at(std::string("val/") + k).get<double>(), 1e-9) << k;

  // dul eval writes the JSON, the table and the visual report.
  auto e = run_dul({"eval", "--checkpoint", run, "--json", d.file("eval.json"), "--report-queries", "3"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("| D->S R@1 | D->S AP | S->D R@1 | S->D AP |"), std::string::npos) << e.out;
  const nlohmann::json ej = read_json(d.file("eval.json"));
  // runs/<name> names its newest run.
  auto byname = run_dul({"eval", "--checkpoint", d.file("runs/t"), "--no-report", "--out", d.file("byname")});
  ASSERT_EQ(byname.exit_code, 0) << byname.err;
  for (const char* dir : {"drone_to_satellite", "satellite_to_drone"})
    EXPECT_EQ(read_json(d.file("byname/metrics.json"))[dir], ej[dir]) << dir;
  // --metric picks the metric plugin (with its defaults); eval.metric.KEY=VALUE sets its keys.
  auto s4g = run_dul({"eval", "--checkpoint", run, "--no-report", "eval.metric.threads=1", "--metric", "sample4geo",
                      "--out", d.file("s4g")});
  ASSERT_EQ(s4g.exit_code, 0) << s4g.err;
  EXPECT_NE(s4g.out.find("Protocol: sample4geo"), std::string::npos) << s4g.out;
  EXPECT_EQ(read_json(d.file("s4g/metrics.json"))["protocol"], "sample4geo");
  EXPECT_EQ(read_json(d.file("s4g/metrics.json"))["results"][0]["metrics"]["protocol"], "sample4geo");
  EXPECT_EQ(read_json(d.file("s4g/metrics.json"))["results"][0]["metrics"]["threads"], 1);  // the override applied
  auto nosuch = run_dul({"eval", "--checkpoint", run, "--no-report", "--metric", "oficial", "--out", d.file("x")});
  EXPECT_EQ(nosuch.exit_code, 2);  // a usage error, as an option out of its range
  EXPECT_NE(nosuch.err.find("oficial"), std::string::npos) << nosuch.err;
  EXPECT_NE(nosuch.err.find("sample4geo"), std::string::npos) << nosuch.err;  // the choices are listed
  auto badkey = run_dul({"eval", "--checkpoint", run, "--no-report", "eval.metric.memory_mb=1", "--out", d.file("x")});
  EXPECT_EQ(badkey.exit_code, 1);
  EXPECT_NE(badkey.err.find("eval.metric.memory_mb"), std::string::npos) << badkey.err;
  const std::string out = run + "/eval/" + fs::path(list_checkpoints(run + "/checkpoints").back()).filename().string();
  EXPECT_TRUE(fs::exists(out + "/metrics.md"));
  EXPECT_EQ(read_json(out + "/metrics.json"), ej);
  const std::string html = test::read_text(out + "/report/report.html");
  EXPECT_NE(html.find("<table>"), std::string::npos);
  for (int i = 0; i < 3; ++i) {
    const cv::Mat grid = cv::imread(out + "/report/topk_" + std::to_string(i) + ".png");
    ASSERT_FALSE(grid.empty()) << i;
    EXPECT_EQ(grid.cols, 160 * (2 + 5)) << "UAV, prompt and the top 5";
    EXPECT_FALSE(cv::imread(out + "/report/heatmap_" + std::to_string(i) + ".png").empty());
    EXPECT_NE(html.find("topk_" + std::to_string(i) + ".png"), std::string::npos);
  }

  // dul descriptors, scored by dul eval-descriptors, give dul eval's numbers in both directions.
  auto ds = run_dul({"descriptors", "--checkpoint", run, "--out", d.file("desc")});
  ASSERT_EQ(ds.exit_code, 0) << ds.err;
  const std::vector<std::pair<std::string, std::pair<std::string, std::string>>> dirs = {
      {"drone_to_satellite", {"query_drone", "gallery_satellite"}},
      {"satellite_to_drone", {"query_satellite", "gallery_drone"}}};
  for (const auto& [dir, lists] : dirs) {
    const std::string q = d.file("desc/" + lists.first), g = d.file("desc/" + lists.second);
    auto ed = run_dul({"eval-descriptors", "--query", q + ".npy", "--query-labels", q + "_labels.npy", "--gallery",
                       g + ".npy", "--gallery-labels", g + "_labels.npy", "--json", d.file(dir + ".json")});
    ASSERT_EQ(ed.exit_code, 0) << ed.err;
    const nlohmann::json j = read_json(d.file(dir + ".json"));
    for (const char* k : {"R@1", "R@5", "R@10", "R@top1", "AP"})
      EXPECT_NEAR(j.at(k).get<double>(), ej.at(dir).at(k).get<double>(), 1e-4) << dir << " " << k;
  }
}

TEST(Inference, BundlesGiveTheCheckpointsDescriptorsInCppAndLoadInPython) {
  test::TempDir d;
  const std::string run = train_run(d);
  const ResolvedConfig rc = resolve_experiment(config_of_checkpoint(run), {});
  DiffusionUavLoc model = load_trained_model(rc.config, run);
  auto data = dataset(rc.config);
  const auto want = extract_sets(model, *data, data->eval_sets(), rc.config.eval);

  for (const std::string mode : {"separate", "merged"}) {
    const std::string dir = d.file("bundle-" + mode);
    std::vector<std::string> args = {"export", run, "--out", dir};
    if (mode == "merged") args.push_back("--merge-lora");
    auto r = run_dul(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(read_json(dir + "/bundle.json").at("lora"), mode);
    EXPECT_EQ(fs::exists(dir + "/lora.safetensors"), mode == "separate");
    LoadedBundle b = load_bundle(dir, {"data.root=" + test::tiny_world().root});
    const auto got = extract_sets(b.model, *data, data->eval_sets(), b.config.config.eval);
    ASSERT_EQ(got.size(), want.size());
    for (size_t s = 0; s < got.size(); ++s) {
      EXPECT_TRUE(torch::allclose(got[s].drone.descriptors, want[s].drone.descriptors, 1e-4, 1e-5)) << mode;
      EXPECT_TRUE(torch::equal(got[s].satellite.descriptors, want[s].satellite.descriptors)) << mode;
    }
  }
  // A bundle that is not what it says it is: each defect an error naming the file and the key.
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> defects = {
      {"key 'format' is \"dul-bundle-9\"",
       [](const std::string& b) { edit_json(b + "/bundle.json", "format", "dul-bundle-9"); }},
      {"but model.safetensors was written with \"separate\"",
       [](const std::string& b) { edit_json(b + "/bundle.json", "lora", "merged"); }},
      {"key 't_star' is 12345", [](const std::string& b) { edit_json(b + "/bundle.json", "t_star", 12345); }},
      {"key 'readout' is \"sideways\"",
       [](const std::string& b) { edit_json(b + "/bundle.json", "readout", "sideways"); }},
      {"does not match its recorded checksum",
       [](const std::string& b) { test::flip_byte_from_end(b + "/model.safetensors", 3); }},
      {"lora.safetensors: tensor", [](const std::string& b) { test::flip_byte_from_end(b + "/lora.safetensors", 3); }},
  };
  for (const auto& [what, damage] : defects) {
    SCOPED_TRACE(what);
    const std::string copy = d.file("damaged");
    fs::remove_all(copy);
    fs::copy(d.file("bundle-separate"), copy, fs::copy_options::recursive);
    damage(copy);
    try {
      load_bundle(copy, {"data.root=" + test::tiny_world().root});
      ADD_FAILURE() << "loaded";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
  if (!test::have_python_torch()) GTEST_SKIP() << test::reference_python() + " with numpy not present";
  EXPECT_EQ(test::run_reference("bundle_check.py", {d.file("bundle-separate"), d.file("bundle-merged")}), 0);
}

TEST(Inference, SelectTScoresEachStepOnTheHeldOutPlaces) {
  test::TempDir d;
  const std::string run = train_run(d);
  auto r = run_dul({"select-t", "--checkpoint", run, "--t", "0,200,900", "--json", d.file("t.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = read_json(d.file("t.json"));
  ASSERT_EQ(j.at("steps").size(), 3u);
  std::vector<int64_t> steps;
  for (const auto& s : j["steps"]) steps.push_back(s.at("t").get<int64_t>());
  EXPECT_EQ(steps, (std::vector<int64_t>{0, 200, 900}));
  EXPECT_NE(std::find(steps.begin(), steps.end(), j.at("best_t").get<int64_t>()), steps.end());
  EXPECT_NE(r.out.find("set model.noise.t_star="), std::string::npos);
  // The t = 200 row is the validation split's evaluation at t* = 200.
  auto e = run_dul({"eval", "--checkpoint", run, "--split", "val", "--no-report", "--json", d.file("val.json"),
                    "model.noise.t_star=200"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const nlohmann::json v = read_json(d.file("val.json"));
  EXPECT_NEAR(j["steps"][1]["drone_to_satellite"]["R@1"].get<double>(), v["drone_to_satellite"]["R@1"].get<double>(),
              1e-9);
  EXPECT_NEAR(j["steps"][1]["satellite_to_drone"]["AP"].get<double>(), v["satellite_to_drone"]["AP"].get<double>(),
              1e-9);
  // Without held-out places, --split val says what to set.
  auto bad = run_dul({"select-t", "--checkpoint", run, "data.val_places=0"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("data.val_places"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace dul
