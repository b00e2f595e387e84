// The scheduler family: a learning-rate multiplier as a pure function of the global step, so
// resuming at step k needs no scheduler state beyond k. apply() sets every param group's lr to
// lr(its base lr (recorded by attach()), step): the base times factor(step) unless a schedule
// fixes its own order of operations.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/optim/optimizer.h>

#include "core/optim/schedulers_options.h"
#include "core/registry/registry.h"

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

// The trainer's provision to every schedule (core/registry/build_context.h).
struct TrainingLength {
  static constexpr const char* what = "the run's total step count";
  static constexpr bool from_host = true;
  int64_t total_steps = 0;
};

struct SchedulerFamily {
  using Product = LrSchedule;
  static constexpr const char* name = "scheduler";
};

}  // namespace dul
