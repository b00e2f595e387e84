// Every optimizer and schedule the sources register, built from its defaults as the loop builds
// it (param groups and total_steps in the build context): an optimizer lowers a quadratic, and
// its state, saved as a checkpoint saves it and loaded into a fresh one, gives the same next
// step; a schedule gives finite, positive learning rates that apply() sets on every group.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include <cmath>
#include <set>
#include <string>

#include "core/optim/optimizer.h"
#include "core/optim/optimizer_state.h"
#include "core/optim/scheduler.h"
#include "core/registry/build_context.h"
#include "core/train/checkpoint.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::shared_ptr<torch::optim::Optimizer> make_optimizer(const std::string& type, const torch::Tensor& w) {
  BuildContext ctx;
  ctx.provide(TrainableGroups{ParamGroups{{"w", {w}, 1.0, true}}});
  return build_component<OptimizerFamily>(ComponentConfig("optimizer", type), ctx);
}

double quadratic_step(torch::optim::Optimizer& opt, const torch::Tensor& w) {
  opt.zero_grad();
  const torch::Tensor loss = (w - 3).pow(2).sum();
  loss.backward();
  opt.step();
  return loss.item<double>();
}

TEST(OptimConformance, EveryRegisteredOptimizerLearnsAndResumesExactly) {
  const std::set<std::string> names = test::registrations_in_sources().at("optimizer");
  ASSERT_GE(names.size(), 3u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    torch::Tensor w = torch::zeros({4}).set_requires_grad(true);
    auto opt = make_optimizer(name, w);
    double first = 0, last = 0;
    for (int k = 0; k < 200; ++k) (k == 0 ? first : last) = quadratic_step(*opt, w);
    EXPECT_LT(last, first);  // at each one's default lr

    // Its state through a checkpoint's names into a fresh optimizer: the next step is the same.
    torch::Tensor w2 = w.detach().clone().set_requires_grad(true);
    auto resumed = make_optimizer(name, w2);
    NamedTensors state;  // copies, as a checkpoint file gives them
    for (const auto& [n, t] : optimizer_state(*opt)) state.emplace_back(n, t.clone());
    load_optimizer_state(*resumed, state, "test");
    quadratic_step(*opt, w);
    quadratic_step(*resumed, w2);
    EXPECT_TRUE(torch::equal(w, w2));
  }
}

TEST(OptimConformance, EveryRegisteredScheduleGivesFiniteRatesOnEveryGroup) {
  const std::set<std::string> names = test::registrations_in_sources().at("scheduler");
  ASSERT_GE(names.size(), 4u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    torch::Tensor a = torch::zeros({2}).set_requires_grad(true), b = torch::zeros({2}).set_requires_grad(true);
    BuildContext ctx;
    ctx.provide(TrainableGroups{ParamGroups{{"a", {a}, 1.0, true}, {"b", {b}, 0.5, true}}});
    ctx.provide(TrainingLength{100});
    auto opt = build_component<OptimizerFamily>(ComponentConfig("optimizer", "sgd"), ctx);
    auto sched = build_component<SchedulerFamily>(ComponentConfig("scheduler", name), ctx);
    sched->attach(*opt);
    for (int64_t step : {0, 1, 50, 99}) {
      const double f = sched->factor(step);
      EXPECT_TRUE(std::isfinite(f) && f >= 0 && f <= 1.0 + 1e-12) << step << ": " << f;
      sched->apply(*opt, step);
      const auto& g = opt->param_groups();
      EXPECT_DOUBLE_EQ(g[0].options().get_lr(), sched->lr(sched->base_lrs()[0], step));
      EXPECT_DOUBLE_EQ(g[1].options().get_lr(), sched->lr(sched->base_lrs()[1], step));
      EXPECT_NEAR(g[1].options().get_lr(), 0.5 * g[0].options().get_lr(), 1e-15);
    }
    EXPECT_GT(sched->factor(1), 0.0);
  }
}

}  // namespace
}  // namespace dul
