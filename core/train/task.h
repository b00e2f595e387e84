// What trains on the generic loop (core/train/loop.h): a task owns its data, its model and its
// loss; the loop owns everything around them (the optimizer from the registry, hooks,
// checkpoints and exact resume, signals, the NaN guard, AMP and the data-parallel gradients).
// The method (experiments/method_task.h) and both stand-in pre-trainings
// (experiments/stand_in_*.cc) are tasks.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <c10/core/Device.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/io/tensor_io.h"
#include "core/optim/optimizer.h"

namespace dul {

class Distributed;

// One micro-batch's loss. `terms` are checked for NaN/Inf (named in the error) and logged as
// their mean over the step's micro-batches, `logs` too; `total` is what backward() takes.
struct MicroLoss {
  torch::Tensor total;
  std::vector<std::pair<std::string, torch::Tensor>> terms;
  std::vector<std::pair<std::string, double>> logs;
  int64_t samples = 0;  // 0: an empty micro-batch (every sample skipped as bad); nothing runs
};

// What a task learns of the loop when it is set up.
struct TaskContext {
  c10::Device device{c10::kCPU};
  Distributed* dist = nullptr;  // rank, world size
  std::string run_dir;
};

class TrainTask {
 public:
  virtual ~TrainTask() = default;
  virtual std::string name() const = 0;  // the progress bar's and the log's label

  // Data, model and losses, on ctx.device. Runs after the run folder exists, before resume.
  virtual void setup(const TaskContext& ctx) = 0;
  // What the optimizer trains, one group per part (rank 0's values are broadcast to all).
  virtual ParamGroups param_groups() = 0;
  // model.safetensors of a checkpoint: written as they are, copied back by name on resume.
  virtual NamedTensors checkpoint_tensors() const = 0;
  // What train.ema averages (empty: nothing), named as in checkpoint_tensors().
  virtual NamedTensors averaged_weights() const { return {}; }
  // Task state that no tensor holds (its own random streams, a loss history), for state.json;
  // its keys join the checkpoint's top level.
  virtual nlohmann::json checkpoint_state() const { return nlohmann::json::object(); }
  virtual void restore_state(const nlohmann::json& /*state*/) {}

  // Loader batches in an epoch; the loop makes batches_per_epoch / accumulate steps of it.
  virtual int64_t batches_per_epoch() const = 0;
  virtual void start_epoch(int64_t epoch, int64_t batch_in_epoch) = 0;
  // Reads the next `n` micro-batches of the epoch for one step; returns how many it has (fewer
  // than n: the epoch's tail, which cannot fill a step).
  virtual int64_t fetch(int64_t n) = 0;
  // Before the step that will be step `step` + 1: seeding of the step's random draws.
  virtual void begin_step(int64_t /*step*/) {}
  // The loss of micro-batch m of the fetched step. `keep_images`: keep visual summaries of it.
  virtual MicroLoss forward(int64_t m, int64_t step, bool keep_images) = 0;
  // After backward and unscaling, before clipping (main rank): extra log values, e.g. the
  // gradient norms of each part.
  virtual void inspect_gradients(std::vector<std::pair<std::string, double>>& /*log*/) {}
  virtual const std::map<std::string, cv::Mat>& images() const {
    static const std::map<std::string, cv::Mat> none;
    return none;
  }
  // After the last step, also after a stop by signal.
  virtual void finish(bool /*completed*/) {}
};

}  // namespace dul
