#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "core/train/checkpoint.h"
#include "core/train/hook.h"
#include "core/train/signals.h"
#include "core/train/tensorboard.h"
#include "experiments/inference.h"
#include "experiments/trainer.h"
#include "losses/loss.h"
#include "modules/weights.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// Test-only plugins: a hook that raises SIGTERM after a given step, a loss that turns NaN.
struct StopAfterOptions {
  int64_t step = 3;
  template <class V>
  void visit(V& v) {
    v("step", step, "raise SIGTERM after this step");
  }
};
class StopAfter final : public Hook {
 public:
  explicit StopAfter(int64_t s) : s_(s) {}
  void after_step(TrainerHost& h, const StepStats&) override {
    if (h.state().step == s_) ::raise(SIGTERM);
  }

 private:
  int64_t s_;
};
const Registration<HookFamily, StopAfterOptions> kStopAfter("test_stop_after", "test: SIGTERM after a step",
                                                            [](const StopAfterOptions& o, BuildContext&) {
                                                              return std::make_shared<StopAfter>(o.step);
                                                            });
struct NanLoss final : Loss {
  torch::Tensor forward(const LossInputs& in, LogValues&) override {
    return in.pred_latent.mean() * std::numeric_limits<float>::quiet_NaN();
  }
};
const Registration<LossFamily, LossCommon> kNan("test_nan", "test: always NaN", [](const LossCommon&, BuildContext&) {
  return std::make_shared<NanLoss>();
});

ResolvedConfig config(const test::TempDir& d, const std::vector<std::string>& overrides) {
  const std::string path = d.file("train.yaml");
  if (!fs::exists(path)) test::write_text(path, test::tiny_train_config(d.file("runs")));
  return resolve_experiment(path, overrides);
}

TrainResult train(const test::TempDir& d, const std::vector<std::string>& overrides, const std::string& resume = "") {
  clear_stop_request();
  TrainInvocation inv{d.file("train.yaml"), overrides, "test", resume};
  return run_training(config(d, overrides), inv);
}

std::map<std::string, torch::Tensor> model_of(const std::string& checkpoint) {
  std::map<std::string, torch::Tensor> out;
  for (auto& [n, t] : load_safetensors(checkpoint + "/model.safetensors")) out[n] = t;
  return out;
}

std::vector<double> losses_of(const std::string& run_dir) {
  std::vector<double> out;
  std::ifstream in(run_dir + "/metrics.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    if (j.contains("loss")) out.push_back(j["loss"].get<double>());
  }
  return out;
}

TEST(Trainer, TheLossFallsOnTheTinyWorld) {
  test::TempDir d;
  const TrainResult r = train(d, {"train.epochs=6", "hooks.2.every_steps=1"});
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.state.step, 36);  // 24 pairs / batch 4 = 6 steps per epoch
  const auto l = losses_of(r.run_dir);
  ASSERT_GE(l.size(), 30u);
  const double first = (l[0] + l[1] + l[2]) / 3, last = (l[l.size() - 1] + l[l.size() - 2] + l[l.size() - 3]) / 3;
  EXPECT_LT(last, 0.8 * first) << first << " -> " << last;
  // The run folder holds what repeats the run.
  for (const char* f : {"config.yaml", "command.txt", "environment.json", "metrics.jsonl"})
    EXPECT_TRUE(fs::exists(r.run_dir + "/" + f)) << f;
  EXPECT_FALSE(list_checkpoints(r.run_dir + "/checkpoints").empty());
}

TEST(Trainer, ResumeReproducesTheUninterruptedRunBitwise) {
  test::TempDir a, b;
  const TrainResult full = train(a, {"train.max_steps=7"});
  ASSERT_TRUE(full.completed);
  // Stopped by SIGTERM after step 4, then resumed to the same end.
  const TrainResult first = train(b, {"train.max_steps=7", "hooks.5.type=test_stop_after", "hooks.5.step=4"});
  EXPECT_FALSE(first.completed);
  EXPECT_EQ(first.state.step, 4);
  ASSERT_FALSE(list_checkpoints(first.run_dir + "/checkpoints").empty());
  const TrainResult second = train(b, {"train.max_steps=7"}, "auto");
  EXPECT_TRUE(second.completed);
  EXPECT_EQ(second.run_dir, first.run_dir);
  EXPECT_EQ(second.state.step, 7);
  const auto ma = model_of(list_checkpoints(full.run_dir + "/checkpoints").back());
  const auto mb = model_of(list_checkpoints(second.run_dir + "/checkpoints").back());
  ASSERT_EQ(ma.size(), mb.size());
  for (const auto& [n, t] : ma) EXPECT_TRUE(torch::equal(t, mb.at(n))) << n;
}

// resume auto never continues a run of another seed: that is another run (a finished seed-0
// demo must not stand in for seed 1). The same seed resumes its own run, even when it is older.
TEST(Trainer, ResumeAutoSkipsARunOfAnotherSeed) {
  test::TempDir d;
  const TrainResult seed0 = train(d, {"train.max_steps=3", "run.seed=0"});
  ASSERT_TRUE(seed0.completed);
  const TrainResult seed1 = train(d, {"train.max_steps=3", "run.seed=1"}, "auto");
  EXPECT_TRUE(seed1.completed);
  EXPECT_NE(seed1.run_dir, seed0.run_dir);
  EXPECT_EQ(seed1.state.step, 3);
  const auto m0 = model_of(list_checkpoints(seed0.run_dir + "/checkpoints").back());
  const auto m1 = model_of(list_checkpoints(seed1.run_dir + "/checkpoints").back());
  bool differs = false;
  for (const auto& [n, t] : m0) differs = differs || !torch::equal(t, m1.at(n));
  EXPECT_TRUE(differs) << "seed 1 ended with seed 0's weights";
  EXPECT_EQ(train(d, {"train.max_steps=3", "run.seed=0"}, "auto").run_dir, seed0.run_dir);  // older, same seed
}

TEST(Trainer, TheWeightAverageIsCheckpointedResumedBitwiseAndTakenForDescriptors) {
  test::TempDir a, b;
  const std::vector<std::string> ema = {"train.max_steps=7", "train.ema.decay=0.9"};
  const TrainResult full = train(a, ema);
  ASSERT_TRUE(full.completed);
  auto with = [&](std::vector<std::string> more) {
    std::vector<std::string> o = ema;
    o.insert(o.end(), more.begin(), more.end());
    return o;
  };
  const TrainResult first = train(b, with({"hooks.5.type=test_stop_after", "hooks.5.step=4"}));
  ASSERT_FALSE(first.completed);
  const TrainResult second = train(b, ema, "auto");
  ASSERT_TRUE(second.completed);
  const std::string ck = list_checkpoints(full.run_dir + "/checkpoints").back();
  const auto ma = model_of(ck);
  const auto mb = model_of(list_checkpoints(second.run_dir + "/checkpoints").back());
  ASSERT_EQ(ma.size(), mb.size());
  int64_t averages = 0;
  for (const auto& [n, t] : ma) {
    EXPECT_TRUE(torch::equal(t, mb.at(n))) << n;
    if (n.rfind("ema.", 0) != 0) continue;
    ++averages;
    ASSERT_TRUE(ma.count(n.substr(4))) << n << " shadows no tensor";
  }
  EXPECT_GT(averages, 0);
  // Some averaged weight differs from its raw weight after 7 steps.
  bool differs = false;
  for (const auto& [n, t] : ma)
    if (n.rfind("ema.", 0) == 0 && !torch::equal(t, ma.at(n.substr(4)))) differs = true;
  EXPECT_TRUE(differs);

  // Descriptors take the average unless train.ema.evaluate is false.
  auto loaded = [&](const std::vector<std::string>& o) {
    std::map<std::string, torch::Tensor> out;
    DiffusionUavLoc m = load_trained_model(config(a, o).config, ck);
    for (auto& [n, t] : state_dict(*m)) out["model." + n] = t;
    return out;
  };
  const auto avg = loaded(ema), raw = loaded(with({"train.ema.evaluate=false"}));
  for (const auto& [n, t] : ma) {
    if (n.rfind("ema.", 0) != 0) continue;
    const std::string w = n.substr(4);
    EXPECT_TRUE(torch::equal(avg.at(w), t)) << w;
    EXPECT_TRUE(torch::equal(raw.at(w), ma.at(w))) << w;
  }
  // A run with the average turned off resumes from a checkpoint that holds one.
  EXPECT_TRUE(train(b, {"train.max_steps=8"}, "auto").completed);
}

TEST(Trainer, ANanLossStopsNamingTheStepAndTheTermOrIsSkipped) {
  test::TempDir d;
  try {
    train(d, {"losses.bad.type=test_nan", "train.max_steps=3"});
    FAIL() << "a NaN loss did not stop training";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("step 0: loss term 'bad' is nan"), std::string::npos) << e.what();
  }
  test::TempDir s;
  const TrainResult r =
      train(s, {"losses.bad.type=test_nan", "train.max_steps=3", "train.on_nan=skip", "train.epochs=1"});
  EXPECT_EQ(r.state.step, 0);
  EXPECT_EQ(r.state.skipped_steps, 6);
}

// The paper's Eq. 19 weighs the image terms by uncertainty; a term the combiner leaves out adds
// weight x value to the total (configs/paper.yaml: the latent term at a fixed weight).
TEST(Trainer, ATermOutsideTheUncertaintyWeightingAddsWeightTimesValue) {
  test::TempDir d;
  const TrainResult r = train(d, {"losses.uncertainty.terms=[swt]", "losses.uncertainty.init_s=0.4",
                                  "losses.latent.weight=0.5", "train.max_steps=1", "hooks.2.every_steps=1"});
  ASSERT_TRUE(r.completed);
  std::ifstream in(r.run_dir + "/metrics.jsonl");
  std::string line;
  nlohmann::json j;
  while (std::getline(in, line) && !j.contains("loss")) j = nlohmann::json::parse(line);
  ASSERT_TRUE(j.contains("loss")) << "no step line in metrics.jsonl";
  const auto& t = j["terms"];
  ASSERT_TRUE(t.contains("swt") && t.contains("latent") && t.contains("uncertainty/s_swt")) << t.dump();
  EXPECT_FALSE(t.contains("uncertainty/s_latent")) << t.dump();
  const double s = t["uncertainty/s_swt"].get<double>();
  EXPECT_NEAR(s, 0.4, 1e-6);
  const double want = std::exp(-s) * t["swt"].get<double>() + s + 0.5 * t["latent"].get<double>();
  EXPECT_NEAR(j["loss"].get<double>(), want, 1e-4 * std::abs(want)) << t.dump();
}

TEST(Trainer, TensorBoardFileIsValid) {
  test::TempDir d;
  const TrainResult r = train(d, {"train.max_steps=4", "hooks.3.every_steps=1", "hooks.3.image_every_steps=2"});
  std::string file;
  for (const auto& e : fs::directory_iterator(r.run_dir + "/tensorboard")) file = e.path().string();
  ASSERT_FALSE(file.empty());
  const auto records = read_tfrecords(file);  // length-prefixed, masked CRC32C checked
  ASSERT_GT(records.size(), 5u);
  EXPECT_NE(records[0].find("brain.Event:2"), std::string::npos);
  bool loss = false, image = false, uncertainty = false;
  for (const auto& rec : records) {
    loss |= rec.find("train/loss") != std::string::npos;
    image |= rec.find("images/prediction") != std::string::npos && rec.find("PNG") != std::string::npos;
    uncertainty |= rec.find("train/latent") != std::string::npos;
  }
  EXPECT_TRUE(loss);
  EXPECT_TRUE(image);
  EXPECT_TRUE(uncertainty);
  // CRC32C of "123456789" is 0xE3069283 (the standard check value).
  EXPECT_EQ(crc32c(reinterpret_cast<const uint8_t*>("123456789"), 9), 0xE3069283u);
}

// The dul executable with the config; returns its pid.
pid_t spawn_train(const test::TempDir& d, const std::vector<std::string>& extra, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<std::string> args{DUL_EXE, "train", d.file("train.yaml")};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    freopen(log.c_str(), "w", stdout);
    freopen((log + ".err").c_str(), "w", stderr);
    ::execv(DUL_EXE, argv.data());
    std::_Exit(127);
  }
  return pid;
}

bool wait_for_checkpoint(const std::string& dir, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (fs::is_directory(dir))
      for (const auto& r : fs::directory_iterator(dir))
        if (!list_checkpoints((r.path() / "checkpoints").string()).empty()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(Trainer, SigkillLeavesALoadableCheckpointAndResumeAutoFinishes) {
  test::TempDir d;
  config(d, {});
  const pid_t pid = spawn_train(d, {"train.epochs=4", "hooks.1.every_steps=1"}, d.file("log"));
  ASSERT_TRUE(wait_for_checkpoint(d.file("runs/t"), 120));
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_exit(pid), 128 + SIGKILL);
  const pid_t again = spawn_train(d, {"train.epochs=4", "hooks.1.every_steps=1", "--resume", "auto"}, d.file("log2"));
  EXPECT_EQ(wait_exit(again), 0) << test::read_text(d.file("log2.err"));
  EXPECT_NE(test::read_text(d.file("log2.err")).find("resumed from"), std::string::npos);
  EXPECT_NE(test::read_text(d.file("log2")).find("finished at step 24"), std::string::npos)
      << test::read_text(d.file("log2"));
}

// 128 + 15, as a shell reports it: a scheduler tells the preempted run from a finished one.
TEST(Trainer, SigtermFinishesTheStepWritesACheckpointAndExits143) {
  test::TempDir d;
  config(d, {});
  const pid_t pid = spawn_train(d, {"train.epochs=20", "hooks.1.every_steps=2"}, d.file("log"));
  ASSERT_TRUE(wait_for_checkpoint(d.file("runs/t"), 120));
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM) << test::read_text(d.file("log.err"));
  const std::string out = test::read_text(d.file("log")), err = test::read_text(d.file("log.err"));
  EXPECT_NE(out.find("stopped at step"), std::string::npos) << out;
  EXPECT_NE(err.find("stopped by signal 15"), std::string::npos) << err;
  // The final checkpoint is at the step it stopped.
  std::string run;
  for (const auto& r : fs::directory_iterator(d.file("runs/t"))) run = r.path().string();
  const auto cps = list_checkpoints(run + "/checkpoints");
  const int64_t last =
      nlohmann::json::parse(test::read_text(cps.back() + "/state.json"))["train"]["step"].get<int64_t>();
  EXPECT_NE(out.find("stopped at step " + std::to_string(last)), std::string::npos) << out;
}

TEST(Trainer, TwoGlooRanksStayIdenticalAndMatchOneRankWithTheSameGlobalBatch) {
  test::TempDir one, two;
  config(one, {});
  config(two, {});
  // Two ranks of batch 2 against one rank of batch 4: the same global batches, hence the same
  // averaged gradients. Plain SGD, so that float rounding in the all-reduce is not amplified
  // the way Adam's normalisation amplifies it for near-zero gradients.
  const std::vector<std::string> common = {"train.epochs=1",        "train.loader.shuffle=false",
                                           "hooks.1.every_steps=3", "hooks.1.every_rank=true",
                                           "losses._delete_=true",  "losses.latent.kind=mse",
                                           "optim._delete_=true",   "optim.type=sgd",
                                           "optim.lr=0.05",         "optim.momentum=0"};
  std::vector<std::string> a = common, b = common;
  a.push_back("train.loader.batch_size=4");
  b.push_back("train.loader.batch_size=2");
  b.insert(b.begin(), {"--nproc", "2"});
  EXPECT_EQ(wait_exit(spawn_train(one, a, one.file("log"))), 0) << test::read_text(one.file("log.err"));
  EXPECT_EQ(wait_exit(spawn_train(two, b, two.file("log"))), 0) << test::read_text(two.file("log.err"));
  std::string run1, run2;
  for (const auto& r : fs::directory_iterator(one.file("runs/t"))) run1 = r.path().string();
  for (const auto& r : fs::directory_iterator(two.file("runs/t"))) run2 = r.path().string();
  const auto m1 = model_of(list_checkpoints(run1 + "/checkpoints").back());
  const std::string last2 = list_checkpoints(run2 + "/checkpoints").back();
  const auto r0 = model_of(last2), r1 = model_of(last2 + "-rank1");
  ASSERT_EQ(m1.size(), r0.size());
  for (const auto& [n, t] : r0) {
    EXPECT_TRUE(torch::equal(t, r1.at(n))) << "ranks differ at " << n;
    EXPECT_TRUE(torch::allclose(t, m1.at(n), 1e-4, 1e-5)) << "one rank and two ranks differ at " << n;
  }
}

}  // namespace
}  // namespace dul
