// The hook family: code that runs around training, each epoch and each step (checkpointing,
// logging, TensorBoard, validation, the learning-rate schedule, timing). after_train always
// runs, also when training stops on an error or a signal, so hooks can close what they opened.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <torch/optim/optimizer.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/registry/registry.h"

namespace dul {

class LrSchedule;
class TrainTask;

struct TrainState {
  int64_t step = 0;                       // optimizer steps taken
  int64_t epoch = 0;                      // the current epoch
  int64_t batch_in_epoch = 0;             // loader batches consumed in the current epoch
  int64_t samples = 0;                    // samples seen (all ranks)
  int64_t skipped_steps = 0;              // steps skipped for non-finite losses
  std::map<std::string, double> metrics;  // the latest validation metrics
  nlohmann::json to_json() const;
  static TrainState from_json(const nlohmann::json& j);
};

struct StepStats {
  double loss = 0;
  std::vector<std::pair<std::string, double>> terms;  // every loss term and its logged sub-values
  double lr = 0;
  double data_s = 0, compute_s = 0;
  int64_t samples = 0;
  bool skipped = false;
};

// What hooks may use of the training loop.
class TrainerHost {
 public:
  virtual ~TrainerHost() = default;
  virtual TrainTask& task() = 0;  // what trains (hooks of one task cast it to what they need)
  virtual const std::string& task_name() const = 0;
  virtual const TrainState& state() const = 0;
  virtual const std::string& run_dir() const = 0;
  virtual bool is_main() const = 0;  // rank 0
  virtual int64_t steps_per_epoch() const = 0;
  virtual int64_t total_steps() const = 0;
  virtual torch::optim::Optimizer& optimizer() = 0;
  virtual LrSchedule& schedule() = 0;
  // Returns its folder. every_rank: ranks > 0 also save theirs, as <name>-rank<r> (for checks).
  virtual std::string save_checkpoint(const std::string& name, bool every_rank = false) = 0;
  virtual const std::map<std::string, cv::Mat>& images() const = 0;  // the latest visual summaries
  virtual void set_metrics(const std::map<std::string, double>& m) = 0;
  virtual bool want_images() const = 0;
  virtual void request_images() = 0;  // the next step keeps visual summaries
};

class Hook {
 public:
  virtual ~Hook() = default;
  virtual void before_train(TrainerHost&) {}
  virtual void before_epoch(TrainerHost&) {}
  virtual void before_step(TrainerHost&) {}
  virtual void after_step(TrainerHost&, const StepStats&) {}
  virtual void after_epoch(TrainerHost&) {}
  virtual void after_train(TrainerHost&, bool completed) {}
  virtual int order() const { return 50; }  // lower runs first
};

struct HookFamily {
  using Product = Hook;
  static constexpr const char* name = "hook";
};

}  // namespace dul
