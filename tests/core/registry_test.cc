#include <gtest/gtest.h>

#include <torch/torch.h>

#include "core/config/yaml_io.h"
#include "core/optim/optimizer.h"
#include "core/optim/scheduler.h"
#include "core/registry.h"

namespace dul {
namespace {

TEST(Registry, DuplicateNamesAreErrorsNamingThem) {
  auto& r = Registry<SchedulerFamily>::instance();
  auto make = [](const NoOptions&, BuildContext&) -> std::shared_ptr<LrSchedule> { return nullptr; };
  r.add<NoOptions>("test_duplicate", "a schedule", "a.cc", make);
  try {
    r.add<NoOptions>("test_duplicate", "again", "b.cc", make);
    FAIL() << "duplicate accepted";
  } catch (const RegistryError& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate scheduler plugin 'test_duplicate' (registered by a.cc and by b.cc)"),
              std::string::npos)
        << e.what();
  }
}

TEST(Registry, UnknownNamesListWhatExists) {
  try {
    Registry<OptimizerFamily>::instance().get("adan");
    FAIL();
  } catch (const RegistryError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown optimizer 'adan' (did you mean 'adam'?); available: adam, adamw, sgd"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(family_or_throw("modul"), RegistryError);
}

TEST(Registry, BuildsFromAComponentConfig) {
  ComponentConfig spec("optimizer", "adamw");
  Field<ComponentConfig>::read(parse_yaml("type: sgd\nlr: 0.5\nmomentum: 0.0\n", "t.yaml"), spec, "optim");
  auto w = torch::zeros({3}, torch::requires_grad());
  BuildContext ctx;
  ctx.objects["param_groups"] = ParamGroups{{"a", {w}, 0.5, true}};
  auto opt = build_component<OptimizerFamily>(spec, ctx);
  ASSERT_EQ(opt->param_groups().size(), 1u);
  EXPECT_DOUBLE_EQ(opt->param_groups()[0].options().get_lr(), 0.25);  // lr x lr_scale
  (w.sum() * 2).backward();
  opt->step();
  EXPECT_TRUE(torch::allclose(w, torch::full({3}, -0.5)));
}

TEST(Schedulers, FactorsFollowTheirFormulas) {
  BuildContext ctx;
  ctx.ints["total_steps"] = 110;
  ComponentConfig spec("scheduler", "cosine");
  Field<ComponentConfig>::read(parse_yaml("warmup_steps: 10\nwarmup_start: 0.1\nmin_factor: 0.0\n", "t"), spec, "sched");
  auto s = build_component<SchedulerFamily>(spec, ctx);
  EXPECT_DOUBLE_EQ(s->factor(0), 0.1);
  EXPECT_DOUBLE_EQ(s->factor(5), 0.55);
  EXPECT_DOUBLE_EQ(s->factor(10), 1.0);
  EXPECT_NEAR(s->factor(60), 0.5, 1e-12);
  EXPECT_NEAR(s->factor(110), 0.0, 1e-12);
  ComponentConfig step("scheduler", "step");
  Field<ComponentConfig>::read(parse_yaml("step_size: 10\ngamma: 0.5\n", "t"), step, "sched");
  auto st = build_component<SchedulerFamily>(step, ctx);
  EXPECT_DOUBLE_EQ(st->factor(9), 1.0);
  EXPECT_DOUBLE_EQ(st->factor(25), 0.25);
}

TEST(Schedulers, ApplyScalesEachGroupsBaseLr) {
  auto a = torch::zeros({1}, torch::requires_grad());
  auto b = torch::zeros({1}, torch::requires_grad());
  BuildContext ctx;
  ctx.objects["param_groups"] = ParamGroups{{"a", {a}, 1.0, true}, {"b", {b}, 10.0, true}};
  auto opt = build_component<OptimizerFamily>(ComponentConfig("optimizer", "adam"), ctx);
  ComponentConfig spec("scheduler", "step");
  Field<ComponentConfig>::read(parse_yaml("step_size: 1\ngamma: 0.5\n", "t"), spec, "sched");
  auto s = build_component<SchedulerFamily>(spec, ctx);
  s->attach(*opt);
  s->apply(*opt, 2);
  EXPECT_DOUBLE_EQ(opt->param_groups()[0].options().get_lr(), 1e-4 * 0.25);
  EXPECT_DOUBLE_EQ(opt->param_groups()[1].options().get_lr(), 1e-3 * 0.25);
}

}  // namespace
}  // namespace dul
