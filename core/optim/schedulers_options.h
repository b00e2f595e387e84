// The options and schemas of core/optim/schedulers.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

// Linear warmup from `start` x to 1 over `steps`, shared by every schedule.
struct WarmupOptions {
  int64_t warmup_steps = 0;
  double warmup_start = 0.01;
  template <class V>
  void visit(V& v) {
    v("warmup_steps", warmup_steps, "steps of linear warmup before the schedule proper");
    v("warmup_start", warmup_start, "lr factor at step 0 of the warmup");
  }
  double factor(int64_t step) const;
  void validate() const {
    require(warmup_steps >= 0, "warmup_steps", "must be >= 0, got {}", warmup_steps);
    require(warmup_start > 0 && warmup_start <= 1, "warmup_start", "must lie in (0, 1], got {}", warmup_start);
  }
};

struct ConstantOptions : WarmupOptions {};

struct CosineOptions : WarmupOptions {
  double min_factor = 0.0;
  template <class V>
  void visit(V& v) {
    WarmupOptions::visit(v);
    v("min_factor", min_factor, "lr factor reached at the last step");
  }
  void validate() const {
    WarmupOptions::validate();
    require(min_factor >= 0 && min_factor <= 1, "min_factor", "must lie in [0, 1]");
  }
};

struct StepOptions : WarmupOptions {
  int64_t step_size = 1000;
  double gamma = 0.1;
  template <class V>
  void visit(V& v) {
    WarmupOptions::visit(v);
    v("step_size", step_size, "steps between two decays");
    v("gamma", gamma, "multiplicative decay at every step_size steps");
  }
  void validate() const {
    WarmupOptions::validate();
    require(step_size > 0, "step_size", "must be > 0, got {}", step_size);
    require(gamma > 0, "gamma", "must be > 0, got {}", gamma);
  }
};

struct RampCosineOptions {
  int64_t ramp_steps = 20;
  template <class V>
  void visit(V& v) {
    v("ramp_steps", ramp_steps, "the factor (step + 1) / ramp_steps multiplies the cosine until it reaches 1");
  }
  void validate() const { require(ramp_steps >= 1, "ramp_steps", "must be >= 1, got {}", ramp_steps); }
};

inline const PluginSchema<ConstantOptions> kConstantSchema("scheduler", "constant",
                                                           "constant learning rate after the warmup");
inline const PluginSchema<CosineOptions> kCosineSchema("scheduler", "cosine",
                                                       "cosine decay to min_factor over the run after the warmup");
inline const PluginSchema<RampCosineOptions> kRampCosineSchema(
    "scheduler", "ramp_cosine", "cosine decay to 0 over the run, times a linear ramp over the first ramp_steps steps");
inline const PluginSchema<StepOptions> kStepSchema("scheduler", "step",
                                                   "multiply by gamma every step_size steps after the warmup");

}  // namespace dul
