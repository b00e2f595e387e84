// PyPI parity of what a training run leaves (scripts/parity.sh): the merged weights of
// `dul export --merge-lora` against peft's merge_and_unload() of the same base and adapters in
// diffusers' ControlNetModel, and dul's TensorBoard files read by the official reader
// (tensorboard's EventAccumulator). Skipped unless the reference interpreter
// ($DUL_REFERENCE_PYTHON) has diffusers, peft and tensorboard.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/io/tensor_io.h"
#include "core/train/tensorboard.h"
#include "modules/controlnet_options.h"
#include "tests/experiments/train_fixture.h"
#include "tests/pypi_parity.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using test::run_dul;

nlohmann::json parity_read_json(const std::string& path) { return nlohmann::json::parse(test::read_text(path)); }

// A tiny training run with the given hooks and overrides; returns its run folder.
std::string parity_train_run(const test::TempDir& d, const std::vector<std::string>& extra) {
  test::write_text(d.file("train.yaml"), test::tiny_train_config(d.file("runs")));
  std::vector<std::string> args{"train", d.file("train.yaml")};
  args.insert(args.end(), extra.begin(), extra.end());
  auto r = run_dul(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return fs::directory_iterator(d.file("runs/t"))->path().string();
}

TEST(PypiParity, MergedExportEqualsPeftMergeAndUnload) {
  if (!test::python_can_import("diffusers, peft, safetensors"))
    GTEST_SKIP() << test::reference_python() << " lacks diffusers or peft (scripts/parity.sh installs them)";
  test::TempDir d;
  // alpha / rank = 2, so that peft's scaling is part of the comparison.
  const std::string run =
      parity_train_run(d, {"train.max_steps=3", "model.lora.rank=4", "model.lora.alpha=8",
                           "hooks=[lr_schedule, {type: checkpoint, every_steps: 3, every_epochs: 0}]"});
  for (const bool merge : {false, true}) {
    std::vector<std::string> args{"export", run, "--out", d.file(merge ? "merged" : "separate")};
    if (merge) args.push_back("--merge-lora");
    auto r = run_dul(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  parity::write_json(d.file("config.json"),
                     parity::diffusers_controlnet_config(ControlNetConfig::preset(Preset::Tiny)));
  parity::write_json(d.file("lora.json"),
                     {{"r", 4}, {"lora_alpha", 8.0}, {"target_modules", {"to_q", "to_k", "to_v", "to_out.0"}}});
  ASSERT_EQ(parity::run_case("peft_merge", d.path(), {d.file("separate")}), 0);

  const auto ref = parity::tensor_map(load_safetensors(d.file("reference.safetensors")));
  std::map<std::string, torch::Tensor> ours;
  for (auto& [name, t] : load_safetensors(d.file("merged/model.safetensors")))
    if (name.rfind("controlnet.", 0) == 0) ours[name.substr(11)] = t;
  ASSERT_EQ(ours.size(), ref.size());
  const auto sep = parity::tensor_map(load_safetensors(d.file("separate/model.safetensors")));
  int64_t adapted = 0;
  for (const auto& [name, theirs] : ref) {
    ASSERT_TRUE(ours.count(name)) << name;
    const bool changed = !torch::equal(theirs, sep.at("controlnet." + name));
    if (changed) {
      ++adapted;
      // W + (alpha / r) B A, in fp32 on both sides: rounding only.
      parity::compare("merged " + name, ours.at(name), theirs, 1e-6);
    } else {
      EXPECT_TRUE(torch::equal(ours.at(name), theirs)) << name << ": not adapted by peft, changed by dul";
    }
  }
  EXPECT_EQ(adapted, 24);  // 3 attention blocks (2 down, 1 mid) x 2 attentions x 4 projections
}

TEST(PypiParity, TensorBoardEventAccumulatorReadsEveryScalarAndImage) {
  if (!test::python_can_import("tensorboard"))
    GTEST_SKIP() << test::reference_python() << " lacks tensorboard (scripts/parity.sh installs it)";
  test::TempDir d;
  // 1. A file written here with values that test the encoding: exact float32 values come back.
  fs::create_directories(d.file("direct"));
  const std::vector<std::pair<int64_t, double>> values = {
      {0, 0.0}, {1, -3.5}, {7, 1e-30}, {1000000, 6.02e23}, {3, 0.1}};
  cv::Mat colour(19, 37, CV_8UC3), grey(5, 3, CV_8UC1);
  for (int y = 0; y < colour.rows; ++y)
    for (int x = 0; x < colour.cols; ++x) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 7, y * 13, (x * y) % 251);
  cv::randu(grey, 0, 255);
  {
    TensorBoardWriter w(d.file("direct"));
    for (const auto& [step, v] : values) w.scalar("a/value", v, step);
    w.image("img/colour", colour, 5);
    w.image("img/grey", grey, 6);
    w.flush();
  }
  fs::create_directories(d.file("direct_out"));
  ASSERT_EQ(parity::run_case("tensorboard", d.file("direct_out"), {d.file("direct")}), 0);
  const nlohmann::json direct = parity_read_json(d.file("direct_out/tensorboard.json"));
  ASSERT_EQ(direct["scalars"]["a/value"].size(), values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(direct["scalars"]["a/value"][i][0].get<int64_t>(), values[i].first);
    EXPECT_EQ(direct["scalars"]["a/value"][i][1].get<double>(),
              static_cast<double>(static_cast<float>(values[i].second)));
  }
  for (const auto& [tag, src] :
       std::vector<std::pair<std::string, cv::Mat>>{{"img/colour", colour}, {"img/grey", grey}}) {
    ASSERT_EQ(direct["images"][tag].size(), 1u) << tag;
    const auto& row = direct["images"][tag][0];
    EXPECT_EQ(row[1].get<int>(), src.cols);
    EXPECT_EQ(row[2].get<int>(), src.rows);
    const cv::Mat back = cv::imread(d.file("direct_out/" + row[3].get<std::string>()), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(back.type(), src.type()) << tag;
    EXPECT_EQ(cv::norm(back, src, cv::NORM_INF), 0.0) << tag;
  }

  // 2. A training run: every step's scalars (metrics.jsonl has the same values) and its images.
  const std::string run = parity_train_run(d, {"train.max_steps=4",
                                               "hooks=[lr_schedule, {type: logger, every_steps: 1}, "
                                               "{type: tensorboard, every_steps: 1, image_every_steps: 2}]"});
  fs::create_directories(d.file("run_out"));
  ASSERT_EQ(parity::run_case("tensorboard", d.file("run_out"), {run + "/tensorboard"}), 0);
  const nlohmann::json tb = parity_read_json(d.file("run_out/tensorboard.json"));
  std::ifstream in(run + "/metrics.jsonl");
  std::string line;
  std::set<std::string> expected_tags{"train/loss", "train/lr", "time/data_s", "time/compute_s"};
  int64_t steps = 0;
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    if (!j.contains("loss")) continue;
    const int64_t step = j["step"].get<int64_t>();
    std::map<std::string, double> want{{"train/loss", j["loss"]}, {"train/lr", j["lr"]}};
    for (const auto& [k, v] : j["terms"].items()) {
      want["train/" + k] = v.get<double>();
      expected_tags.insert("train/" + k);
    }
    for (const auto& [tag, v] : want) {
      bool found = false;
      for (const auto& e : tb["scalars"][tag])
        if (e[0].get<int64_t>() == step) {
          found = true;
          EXPECT_EQ(e[1].get<double>(), static_cast<double>(static_cast<float>(v))) << tag << " at step " << step;
        }
      EXPECT_TRUE(found) << tag << " at step " << step;
    }
    ++steps;
  }
  EXPECT_EQ(steps, 4);
  std::set<std::string> got;
  for (const auto& [tag, _] : tb["scalars"].items()) got.insert(tag);
  EXPECT_EQ(got, expected_tags);
  ASSERT_FALSE(tb["images"].empty());
  for (const auto& [tag, rows] : tb["images"].items()) {
    EXPECT_EQ(rows.size(), 2u) << tag << " (steps 2 and 4)";
    for (const auto& row : rows) {
      const cv::Mat img = cv::imread(d.file("run_out/" + row[3].get<std::string>()), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(img.empty()) << tag;
      EXPECT_EQ(img.cols, row[1].get<int>());
      EXPECT_EQ(img.rows, row[2].get<int>());
    }
  }
}

}  // namespace
}  // namespace dul
