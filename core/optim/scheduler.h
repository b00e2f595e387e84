// The scheduler family: a learning-rate multiplier as a pure function of the global step, so
// resuming at step k needs no scheduler state beyond k. apply() sets every param group's lr to
// lr(its base lr (recorded by attach()), step): the base times factor(step) unless a schedule
// fixes its own order of operations.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/optim/optimizer.h>

#include "core/registry.h"

namespace dul {

class LrSchedule {
 public:
  virtual ~LrSchedule() = default;
  virtual double factor(int64_t step) const = 0;
  virtual double lr(double base, int64_t step) const { return base * factor(step); }

  void attach(torch::optim::Optimizer& opt);
  void apply(torch::optim::Optimizer& opt, int64_t step) const;
  const std::vector<double>& base_lrs() const { return base_lrs_; }

 private:
  std::vector<double> base_lrs_;
};

struct SchedulerFamily {
  using Product = LrSchedule;
  static constexpr const char* name = "scheduler";
};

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

}  // namespace dul
