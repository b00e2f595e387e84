// The built-in hooks: lr_schedule, checkpoint, logger (console and JSONL), tensorboard, timing.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include "core/registry/build_context.h"
#include "core/train/hooks/basic_hooks_options.h"

#include <fmt/format.h>

#include "core/io/atomic_file.h"
#include "core/optim/scheduler.h"
#include "core/runtime/log.h"
#include "core/runtime/progress.h"
#include "core/train/checkpoint.h"
#include "core/train/hook.h"
#include "core/train/tensorboard.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// Sets the learning rate of every param group before each step.
class LrScheduleHook final : public Hook {
 public:
  void before_step(TrainerHost& h) override { h.schedule().apply(h.optimizer(), h.state().step); }
  int order() const override { return 0; }
};

class CheckpointHook final : public Hook {
 public:
  explicit CheckpointHook(CheckpointOptions o) : o_(std::move(o)) {}
  void after_step(TrainerHost& h, const StepStats& s) override {
    if (!s.skipped && o_.every_steps > 0 && h.state().step % o_.every_steps == 0) save(h);
  }
  void after_epoch(TrainerHost& h) override {
    if (o_.every_epochs > 0 && h.state().epoch % o_.every_epochs == 0) save(h);
    if (!o_.best_metric.empty() && h.state().metrics.count(o_.best_metric)) {
      const double v = h.state().metrics.at(o_.best_metric);
      if (best_.empty() || (o_.best_is_max ? v > best_value_ : v < best_value_)) {
        best_value_ = v;
        best_ = fs::path(last_saved_.empty() ? save(h) : last_saved_).filename().string();
        if (h.is_main())
          write_file_atomic(h.run_dir() + "/checkpoints/best.txt", best_ + " " + std::to_string(v) + "\n");
      }
    }
  }
  void after_train(TrainerHost& h, bool) override {
    if (o_.final && saved_at_ != h.state().step) save(h);
  }
  int order() const override { return 90; }  // after validation, which sets the metrics

 private:
  std::string save(TrainerHost& h) {
    if (saved_at_ == h.state().step) return last_saved_;
    last_saved_ = h.save_checkpoint(fmt::format("step-{:08d}", h.state().step), o_.every_rank);
    saved_at_ = h.state().step;
    if (h.is_main())
      prune_checkpoints(h.run_dir() + "/checkpoints", o_.keep_last,
                        best_.empty() ? std::vector<std::string>{} : std::vector<std::string>{best_});
    return last_saved_;
  }
  CheckpointOptions o_;
  int64_t saved_at_ = -1;
  std::string last_saved_, best_;
  double best_value_ = 0;
};

class LoggerHook final : public Hook {
 public:
  explicit LoggerHook(LoggerOptions o) : o_(o) {}
  void before_train(TrainerHost& h) override {
    if (!h.is_main()) return;
    jsonl_.open(h.run_dir() + "/metrics.jsonl", std::ios::app);
    if (o_.progress)
      bar_ = std::make_unique<Progress>(h.task_name(), h.total_steps(), ProgressOptions{10.0, 0.2, 24, "step"});
    if (bar_) bar_->advance(h.state().step);
  }
  void after_step(TrainerHost& h, const StepStats& s) override {
    if (!h.is_main()) return;
    if (bar_) {
      std::vector<std::pair<std::string, double>> v{{"loss", s.loss}};
      for (const auto& t : s.terms)
        if (t.first.find('/') == std::string::npos) v.push_back(t);
      v.emplace_back("lr", s.lr);
      bar_->set_values(v);
      bar_->advance(1);
    }
    if (h.state().step % o_.every_steps != 0) return;
    nlohmann::json j{{"step", h.state().step}, {"epoch", h.state().epoch}, {"loss", s.loss},      {"lr", s.lr},
                     {"data_s", s.data_s},     {"compute_s", s.compute_s}, {"skipped", s.skipped}};
    for (const auto& [k, v] : s.terms) j["terms"][k] = v;
    jsonl_ << j.dump() << "\n";
    jsonl_.flush();
  }
  void after_epoch(TrainerHost& h) override {
    if (!h.is_main() || h.state().metrics.empty()) return;
    nlohmann::json j{{"step", h.state().step}, {"epoch", h.state().epoch}, {"validation", h.state().metrics}};
    jsonl_ << j.dump() << "\n";
    jsonl_.flush();
  }
  void after_train(TrainerHost& h, bool) override {
    if (bar_) bar_->finish();
    bar_.reset();
    jsonl_.close();
  }
  int order() const override { return 80; }

 private:
  LoggerOptions o_;
  std::ofstream jsonl_;
  std::unique_ptr<Progress> bar_;
};

class TensorBoardHook final : public Hook {
 public:
  explicit TensorBoardHook(TensorBoardOptions o) : o_(o) {}
  void before_train(TrainerHost& h) override {
    if (h.is_main()) tb_ = std::make_unique<TensorBoardWriter>(h.run_dir() + "/tensorboard");
  }
  void before_step(TrainerHost& h) override {
    if (o_.image_every_steps > 0 && (h.state().step + 1) % o_.image_every_steps == 0) h.request_images();
  }
  void after_step(TrainerHost& h, const StepStats& s) override {
    if (!tb_) return;
    const int64_t step = h.state().step;
    if (step % o_.every_steps == 0) {
      tb_->scalar("train/loss", s.loss, step);
      tb_->scalar("train/lr", s.lr, step);
      for (const auto& [k, v] : s.terms) tb_->scalar("train/" + k, v, step);
      tb_->scalar("time/data_s", s.data_s, step);
      tb_->scalar("time/compute_s", s.compute_s, step);
    }
    if (o_.image_every_steps > 0 && step % o_.image_every_steps == 0)
      for (const auto& [k, img] : h.images()) tb_->image("images/" + k, img, step);
    tb_->flush();
  }
  void after_epoch(TrainerHost& h) override {
    if (!tb_) return;
    for (const auto& [k, v] : h.state().metrics) tb_->scalar(k, v, h.state().step);
    tb_->flush();
  }
  void after_train(TrainerHost&, bool) override {
    if (tb_) tb_->flush();
    tb_.reset();
  }
  int order() const override { return 85; }

 private:
  TensorBoardOptions o_;
  std::unique_ptr<TensorBoardWriter> tb_;
};

// Data wait against compute, per epoch and in total.
class TimingHook final : public Hook {
 public:
  void after_step(TrainerHost&, const StepStats& s) override {
    data_ += s.data_s;
    compute_ += s.compute_s;
    steps_ += 1;
  }
  void after_epoch(TrainerHost& h) override { report(h, "epoch " + std::to_string(h.state().epoch)); }
  void after_train(TrainerHost& h, bool) override { report(h, "training"); }
  int order() const override { return 95; }

 private:
  void report(TrainerHost& h, const std::string& what) {
    if (!h.is_main() || steps_ == 0) return;
    const double total = data_ + compute_;
    spdlog::info("{}: {} steps, {:.3f} s/step, data wait {:.1f}% ({:.3f} s/step), compute {:.3f} s/step", what, steps_,
                 total / steps_, 100 * data_ / std::max(1e-9, total), data_ / steps_, compute_ / steps_);
    if (what != "training") data_ = compute_ = 0, steps_ = 0;
  }
  double data_ = 0, compute_ = 0;
  int64_t steps_ = 0;
};

const Registration<HookFamily, NoOptions> kLr(kLrSchema, [](const NoOptions&, BuildContext&) {
  return std::make_shared<LrScheduleHook>();
});
const Registration<HookFamily, CheckpointOptions> kCheckpoint(kCheckpointSchema,
                                                              [](const CheckpointOptions& o, BuildContext&) {
                                                                return std::make_shared<CheckpointHook>(o);
                                                              });
const Registration<HookFamily, LoggerOptions> kLogger(kLoggerSchema, [](const LoggerOptions& o, BuildContext&) {
  return std::make_shared<LoggerHook>(o);
});
const Registration<HookFamily, TensorBoardOptions> kTensorBoard(kTensorBoardSchema,
                                                                [](const TensorBoardOptions& o, BuildContext&) {
                                                                  return std::make_shared<TensorBoardHook>(o);
                                                                });
const Registration<HookFamily, NoOptions> kTiming(kTimingSchema, [](const NoOptions&, BuildContext&) {
  return std::make_shared<TimingHook>();
});

}  // namespace
}  // namespace dul
