// constant, cosine and step schedules, each after an optional linear warmup, and ramp_cosine.
// The total step count comes from the loop (TrainingLength in the build context), not from YAML.
#include <algorithm>
#include <cmath>
#include "core/optim/schedulers_options.h"
#include "core/registry/build_context.h"

#include "core/optim/scheduler.h"

namespace dul {

void LrSchedule::attach(torch::optim::Optimizer& opt) {
  base_lrs_.clear();
  for (auto& g : opt.param_groups()) base_lrs_.push_back(g.options().get_lr());
}

void LrSchedule::apply(torch::optim::Optimizer& opt, int64_t step) const {
  auto& groups = opt.param_groups();
  for (size_t i = 0; i < groups.size() && i < base_lrs_.size(); ++i) groups[i].options().set_lr(lr(base_lrs_[i], step));
}

double WarmupOptions::factor(int64_t step) const {
  if (warmup_steps <= 0 || step >= warmup_steps) return 1.0;
  return warmup_start + (1.0 - warmup_start) * static_cast<double>(step) / static_cast<double>(warmup_steps);
}

namespace {

class Constant final : public LrSchedule {
 public:
  explicit Constant(ConstantOptions o) : o_(o) {}
  double factor(int64_t step) const override { return o_.factor(step); }

 private:
  ConstantOptions o_;
};

class Cosine final : public LrSchedule {
 public:
  Cosine(CosineOptions o, int64_t total) : o_(o), total_(std::max<int64_t>(total, 1)) {}
  double factor(int64_t step) const override {
    if (step < o_.warmup_steps) return o_.factor(step);
    const double span = std::max<int64_t>(1, total_ - o_.warmup_steps);
    const double t = std::min(1.0, static_cast<double>(step - o_.warmup_steps) / span);
    return o_.min_factor + (1.0 - o_.min_factor) * 0.5 * (1.0 + std::cos(M_PI * t));
  }

 private:
  CosineOptions o_;
  int64_t total_;
};

// The stand-in pre-trainings' schedule (experiments/stand_in_weights.h): a cosine over the whole
// run to 0, times a ramp min(1, (step + 1) / ramp_steps). lr() keeps the order of operations,
// and pi to 15 digits, that the stand-ins were first trained with, so their weights stay the
// same bit for bit.
class RampCosine final : public LrSchedule {
 public:
  RampCosine(RampCosineOptions o, int64_t total) : o_(o), total_(std::max<int64_t>(total, 1)) {}
  double factor(int64_t step) const override { return lr(1.0, step); }
  double lr(double base, int64_t step) const override {
    const double ramp = std::min(1.0, static_cast<double>(step + 1) / static_cast<double>(o_.ramp_steps));
    return base * ramp * 0.5 *
           (1 + std::cos(3.14159265358979 * static_cast<double>(step) / static_cast<double>(total_)));
  }

 private:
  RampCosineOptions o_;
  int64_t total_;
};

class Step final : public LrSchedule {
 public:
  explicit Step(StepOptions o) : o_(o) {}
  double factor(int64_t step) const override {
    if (step < o_.warmup_steps) return o_.factor(step);
    return std::pow(o_.gamma, static_cast<double>((step - o_.warmup_steps) / o_.step_size));
  }

 private:
  StepOptions o_;
};

const Registration<SchedulerFamily, ConstantOptions> kConstant(kConstantSchema,
                                                               [](const ConstantOptions& o, BuildContext&) {
                                                                 return std::make_shared<Constant>(o);
                                                               });
const Registration<SchedulerFamily, CosineOptions> kCosine(kCosineSchema, [](const CosineOptions& o,
                                                                             BuildContext& ctx) {
  return std::make_shared<Cosine>(o, ctx.need<TrainingLength>().total_steps);
});
const Registration<SchedulerFamily, RampCosineOptions> kRampCosine(kRampCosineSchema, [](const RampCosineOptions& o,
                                                                                         BuildContext& ctx) {
  return std::make_shared<RampCosine>(o, ctx.need<TrainingLength>().total_steps);
});
const Registration<SchedulerFamily, StepOptions> kStep(kStepSchema, [](const StepOptions& o, BuildContext&) {
  return std::make_shared<Step>(o);
});

}  // namespace
}  // namespace dul
