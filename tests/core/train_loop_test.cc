// The generic loop (core/train/loop.h) with a task of its own, outside the method: least
// squares on a fixed data set. What every task gets from it: the optimizer and schedule from
// the registry, checkpoints and an exact resume, the stop on a signal and the NaN guard.
#include <gtest/gtest.h>

#include <signal.h>

#include <torch/torch.h>

#include <filesystem>
#include <limits>
#include <set>
#include <string>

#include "core/error.h"
#include "core/train/loop.h"
#include "core/train/signals.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// y = x w* over 64 fixed samples; batches of 8 in a fixed order; `nan_at`: the loss of that
// step is NaN once.
class LeastSquares final : public TrainTask {
 public:
  explicit LeastSquares(int64_t nan_at = -1) : nan_at_(nan_at) {}
  std::string name() const override { return "least squares"; }
  void setup(const TaskContext&) override {
    torch::manual_seed(7);
    x_ = torch::randn({64, 5});
    y_ = torch::mm(x_, torch::arange(1, 6, torch::kFloat).unsqueeze(1));
    w_ = torch::zeros({5, 1}).set_requires_grad(true);
  }
  ParamGroups param_groups() override { return {{"w", {w_}, 1.0, true}}; }
  NamedTensors checkpoint_tensors() const override { return {{"w", w_}}; }
  int64_t batches_per_epoch() const override { return 8; }
  void start_epoch(int64_t, int64_t batch) override { next_ = batch; }
  int64_t fetch(int64_t n) override {
    const int64_t got = std::min(n, batches_per_epoch() - next_);
    first_ = next_;
    next_ += got;
    return got;
  }
  MicroLoss forward(int64_t m, int64_t step, bool) override {
    const int64_t b = first_ + m;
    const torch::Tensor x = x_.slice(0, 8 * b, 8 * b + 8), y = y_.slice(0, 8 * b, 8 * b + 8);
    torch::Tensor mse = (torch::mm(x, w_) - y).pow(2).mean();
    if (step == nan_at_ && !fired_) {
      fired_ = true;
      mse = mse * std::numeric_limits<float>::quiet_NaN();
    }
    MicroLoss l;
    l.total = mse;
    l.terms = {{"mse", mse}};
    l.samples = 8;
    return l;
  }
  torch::Tensor w_;

 private:
  int64_t nan_at_;
  bool fired_ = false;
  torch::Tensor x_, y_;
  int64_t next_ = 0, first_ = 0;
};

LoopSetup setup(const test::TempDir& d, const std::string& folder, int64_t epochs) {
  LoopSetup s;
  s.options.epochs = epochs;
  s.options.accumulate = 2;
  s.options.clip_grad_norm = 0;
  s.optimizer = ComponentConfig("optimizer", "sgd");
  s.optimizer.options.set("lr", Field<double>::write(0.05));
  s.scheduler = ComponentConfig("scheduler", "cosine");
  for (const char* t : {"lr_schedule", "checkpoint", "logger"}) s.hooks.items.emplace_back("hook", t);
  s.hooks.items[1].options.set("every_steps", Field<int64_t>::write(1));
  s.hooks.items[2].options.set("progress", Field<bool>::write(false));
  s.folder.base = d.file(folder);
  s.folder.fixed = true;
  s.folder.resume = "auto";
  s.folder.config_yaml = "least squares\n";
  s.device = "cpu";
  return s;
}

TEST(TrainLoop, ATaskOfItsOwnTrainsAndResumesBitForBit) {
  test::TempDir d;
  clear_stop_request();
  LeastSquares whole;
  const TrainResult r = run_loop(whole, setup(d, "whole", 3));
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.state.step, 12);  // 8 batches / accumulate 2 = 4 steps per epoch
  EXPECT_EQ(r.state.samples, 3 * 64);
  // It learns: the largest error of w falls from 5 (w = 0).
  EXPECT_LT((whole.w_ - torch::arange(1, 6, torch::kFloat).unsqueeze(1)).abs().max().item<float>(), 2.5f);

  // Stopped by a signal after its first step: a checkpoint, then the rest from it.
  LeastSquares first;
  install_stop_handlers();
  ::raise(SIGTERM);
  const TrainResult stopped = run_loop(first, setup(d, "parts", 3));
  clear_stop_request();
  EXPECT_FALSE(stopped.completed);
  EXPECT_EQ(stopped.state.step, 1);
  LeastSquares rest;
  const TrainResult resumed = run_loop(rest, setup(d, "parts", 3));
  EXPECT_TRUE(resumed.completed);
  EXPECT_EQ(resumed.state.step, 12);
  EXPECT_TRUE(torch::equal(rest.w_, whole.w_));
  EXPECT_TRUE(fs::exists(d.file("parts/metrics.jsonl")));
}

TEST(TrainLoop, TheNanGuardNamesTheTermOrSkipsTheStep) {
  test::TempDir d;
  clear_stop_request();
  LeastSquares stops(2);
  try {
    run_loop(stops, setup(d, "stop", 1));
    ADD_FAILURE() << "a NaN loss did not stop the run";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("step 2: loss term 'mse' is nan"), std::string::npos) << e.what();
  }
  LoopSetup s = setup(d, "skip", 1);
  s.options.on_nan = NanPolicy::Skip;
  LeastSquares skips(2);
  const TrainResult r = run_loop(skips, s);
  EXPECT_EQ(r.state.skipped_steps, 1);
  EXPECT_EQ(r.state.step, 3);  // 4 loader steps, one skipped
  EXPECT_TRUE(torch::isfinite(skips.w_).all().item<bool>());
}

// Every hook the sources register runs, from its defaults, on a task of the test's own; a hook
// that needs another kind of task (validation needs the method's model) says so, naming it.
TEST(TrainLoop, EveryRegisteredHookRunsOrNamesTheTaskItNeeds) {
  const std::set<std::string> names = test::registrations_in_sources().at("hook");
  ASSERT_GE(names.size(), 5u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    test::TempDir d;
    clear_stop_request();
    LoopSetup s = setup(d, "run", 2);
    s.hooks.items = {ComponentConfig("hook", "lr_schedule")};
    if (name != "lr_schedule") s.hooks.items.emplace_back("hook", name);
    LeastSquares task;
    try {
      const TrainResult r = run_loop(task, s);
      EXPECT_TRUE(r.completed);
      EXPECT_EQ(r.state.step, 8);
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("'least squares'"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dul
