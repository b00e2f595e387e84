// The options and schemas of core/train/hooks/basic_hooks.cc's plugins: torch-free, so dul-lite
// knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

struct CheckpointOptions {
  int64_t every_steps = 0;   // 0: off
  int64_t every_epochs = 1;  // 0: off
  int keep_last = 3;
  std::string best_metric;  // e.g. "val/drone->satellite/R@1": keep the best checkpoint by it
  bool best_is_max = true;
  bool final = true;        // a checkpoint when training ends (also on a signal)
  bool every_rank = false;  // distributed runs: every rank saves its own (for consistency checks)
  template <class V>
  void visit(V& v) {
    v("every_steps", every_steps, "save every N optimizer steps (0: off)");
    v("every_epochs", every_epochs, "save every N epochs (0: off)");
    v("keep_last", keep_last, "keep this many of the newest checkpoints");
    v("best_metric", best_metric, "also keep the best checkpoint by this validation metric (empty: none)");
    v("best_is_max", best_is_max, "larger values of best_metric are better");
    v("final", final, "save when training ends, normally or on SIGINT/SIGTERM");
    v("every_rank", every_rank, "distributed runs: every rank also saves its own copy (<name>-rank<r>), for checks");
  }
  void validate() const {
    require(every_steps >= 0, "every_steps", "must be >= 0 (0: off), got {}", every_steps);
    require(every_epochs >= 0, "every_epochs", "must be >= 0 (0: off), got {}", every_epochs);
    require(keep_last >= 1, "keep_last", "must be >= 1, got {}", keep_last);
  }
};

struct LoggerOptions {
  int64_t every_steps = 10;  // JSONL and console log lines
  bool progress = true;
  template <class V>
  void visit(V& v) {
    v("every_steps", every_steps, "write a metrics line every N steps");
    v("progress", progress, "a progress bar with the loss terms and it/s");
  }
  void validate() const { require(every_steps >= 1, "every_steps", "must be >= 1, got {}", every_steps); }
};

struct TensorBoardOptions {
  int64_t every_steps = 10;
  int64_t image_every_steps = 100;  // 0: no images
  template <class V>
  void visit(V& v) {
    v("every_steps", every_steps, "scalars every N steps");
    v("image_every_steps", image_every_steps, "prompt / prediction / target images every N steps (0: never)");
  }
  void validate() const {
    require(every_steps >= 1, "every_steps", "must be >= 1, got {}", every_steps);
    require(image_every_steps >= 0, "image_every_steps", "must be >= 0 (0: never), got {}", image_every_steps);
  }
};

inline const PluginSchema<NoOptions> kLrSchema(
    "hook", "lr_schedule", "sets each param group's learning rate from the schedule before every step");
inline const PluginSchema<CheckpointOptions> kCheckpointSchema(
    "hook", "checkpoint", "atomic checkpoints every N steps or epochs; keeps the last K and the best by a metric");
inline const PluginSchema<LoggerOptions> kLoggerSchema(
    "hook", "logger", "console progress bar with the loss terms and it/s; metrics.jsonl");
inline const PluginSchema<TensorBoardOptions> kTensorBoardSchema(
    "hook", "tensorboard", "TensorBoard event files: every loss term, the lr, the uncertainty weights, images");
inline const PluginSchema<NoOptions> kTimingSchema("hook", "timing",
                                                   "data wait against compute time, per epoch and in total");

}  // namespace dul
