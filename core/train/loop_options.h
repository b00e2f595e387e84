// What the generic training loop (core/train/loop.h) needs to know of a run, whatever trains:
// its length, accumulation, clipping, precision, the NaN policy, distribution and the weight
// average. The method's `train:` section (experiments/train_options.h) adds its own keys.
#pragma once

#include <cstdint>
#include <string>

#include "core/config/fields.h"

namespace dul {

struct EmaOptions {
  double decay = 0.0;      // 0: off
  int64_t start_step = 0;  // the shadows copy the weights until this step, then average
  bool evaluate = true;    // eval, descriptors and export take the average when a checkpoint holds one

  bool enabled() const { return decay > 0; }
  template <class V>
  void visit(V& v) {
    v("decay", decay,
      "keep an exponential moving average of the trainable weights with this decay (0: off); checkpoints save it as "
      "ema.<name>, and eval, descriptors and export use it");
    v("start_step", start_step, "the average copies the weights up to this step, then starts averaging");
    v("evaluate", evaluate,
      "eval, descriptors, select-t and export take the average when the checkpoint holds one (false: the raw weights)");
  }
  void validate() const {
    require(decay >= 0 && decay < 1, "decay", "must be in [0, 1)");
    require(start_step >= 0, "start_step", "must be >= 0");
  }
};

enum class Precision { Fp32, Fp16, Bf16 };
inline const EnumTable<Precision>& enum_table(Precision) {
  static const EnumTable<Precision> t = {
      {"fp32", Precision::Fp32}, {"fp16", Precision::Fp16}, {"bf16", Precision::Bf16}};
  return t;
}
enum class NanPolicy { Stop, Skip };
inline const EnumTable<NanPolicy>& enum_table(NanPolicy) {
  static const EnumTable<NanPolicy> t = {{"stop", NanPolicy::Stop}, {"skip", NanPolicy::Skip}};
  return t;
}

struct LoopOptions {
  int64_t epochs = 1;
  int64_t max_steps = 0;                  // 0: the epochs decide
  int64_t accumulate = 1;                 // loader batches per optimizer step
  double clip_grad_norm = 1.0;            // 0: no clipping
  Precision precision = Precision::Fp32;  // fp16 / bf16: CUDA autocast (fp16 with loss scaling)
  NanPolicy on_nan = NanPolicy::Stop;
  std::string backend = "auto";  // distributed: auto (nccl on CUDA, else gloo), gloo, nccl
  double dist_timeout_s = 600;
  EmaOptions ema;  // a moving average of the weights: core/train/ema.h
};

}  // namespace dul
