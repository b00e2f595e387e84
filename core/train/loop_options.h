// What the generic training loop (core/train/loop.h) needs to know of a run, whatever trains:
// its length, accumulation, clipping, precision, the NaN policy, distribution and the weight
// average. The method's `train:` section (experiments/train_options.h) adds its own keys.
#pragma once

#include <cstdint>
#include <string>

#include "core/config/fields.h"
#include "core/train/ema.h"

namespace dul {

enum class Precision { Fp32, Fp16, Bf16 };
const EnumTable<Precision>& enum_table(Precision);
enum class NanPolicy { Stop, Skip };
const EnumTable<NanPolicy>& enum_table(NanPolicy);

struct LoopOptions {
  int64_t epochs = 1;
  int64_t max_steps = 0;        // 0: the epochs decide
  int64_t accumulate = 1;       // loader batches per optimizer step
  double clip_grad_norm = 1.0;  // 0: no clipping
  Precision precision = Precision::Fp32;  // fp16 / bf16: CUDA autocast (fp16 with loss scaling)
  NanPolicy on_nan = NanPolicy::Stop;
  std::string backend = "auto";  // distributed: auto (nccl on CUDA, else gloo), gloo, nccl
  double dist_timeout_s = 600;
  EmaOptions ema;                // a moving average of the weights: core/train/ema.h
};

}  // namespace dul
