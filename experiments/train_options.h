// The `train:` section: the generic loop's settings (core/train/loop_options.h) and the
// method's own (the optimizer, schedule, losses and hooks have their own sections).
#pragma once

#include <string>

#include "core/config/fields.h"
#include "core/train/loop_options.h"
#include "datasets/batch_loader.h"

namespace dul {

// The loop's keys and the method's, visited in one order (the config reference lists them so).
struct TrainOptions : LoopOptions {
  LoaderOptions loader;
  bool save_all_parameters = false;  // checkpoints hold every tensor, not only the trainable ones
  bool log_grad_norms = false;       // grad/<part> in the log: see experiments/grad_norms.h

  template <class V>
  void visit(V& v) {
    v("epochs", epochs, "passes over the training pairs");
    v("max_steps", max_steps, "stop after this many optimizer steps (0: after the epochs)");
    v("loader", loader, "batching");
    v("accumulate", accumulate, "loader batches per optimizer step (gradient accumulation)");
    v("clip_grad_norm", clip_grad_norm, "clip the global gradient norm to this (0: off)");
    v("precision", precision, "fp32, or fp16 / bf16 autocast on CUDA (fp16 with dynamic loss scaling)");
    v("on_nan", on_nan, "a NaN or Inf loss: stop (naming the step and the term) or skip the step");
    v("save_all_parameters", save_all_parameters,
      "checkpoints hold every tensor of the model, not only the trainable ones");
    v("backend", backend, "distributed backend: auto, gloo or nccl");
    v("dist_timeout_s", dist_timeout_s, "distributed rendezvous and collective timeout (s)");
    v("log_grad_norms", log_grad_norms,
      "log each model part's gradient norm (grad/<part>: the slots, the ControlNet's cross-attention and condition "
      "embedding) before clipping");
    v("ema", ema, "exponential moving average of the trainable weights");
  }
  void validate() const {
    // Upper bounds far above any real run, so that step counts cannot overflow.
    require(epochs >= 1 && epochs <= 1000000, "epochs", "must be in [1, 1000000]");
    require(max_steps >= 0 && max_steps <= 1000000000000, "max_steps", "must be in [0, 1e12]");
    require(accumulate >= 1 && accumulate <= 65536, "accumulate", "must be in [1, 65536]");
    require(clip_grad_norm >= 0, "clip_grad_norm", "must be >= 0");
    require(backend == "auto" || backend == "gloo" || backend == "nccl", "backend", "must be auto, gloo or nccl");
  }
};

}  // namespace dul
