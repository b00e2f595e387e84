#include <gtest/gtest.h>

#include <functional>

#include <torch/torch.h>

#include "core/config/yaml_io.h"
#include "core/optim/optimizer.h"
#include "core/optim/scheduler.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"

namespace dul {
namespace {

// What registrations record for verify_registries(), taken back out of the process-wide list.
std::vector<std::string> errors_of(const std::function<void()>& register_them) {
  auto& all = registration_errors();
  const size_t before = all.size();
  register_them();
  std::vector<std::string> out(all.begin() + static_cast<std::ptrdiff_t>(before), all.end());
  all.resize(before);
  return out;
}

struct OtherOptions {
  int64_t k = 0;
  template <class V>
  void visit(V& v) {
    v("k", k, "a key");
  }
};

TEST(Registry, DuplicateNamesAreErrorsNamingThem) {
  PluginFamily f("scheduler");
  PluginInfo a, b;
  a.name = b.name = "test_duplicate";
  a.source = "a_options.h";
  b.source = "b_options.h";
  const auto errors = errors_of([&] { f.add(a), f.add(b); });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "duplicate scheduler plugin 'test_duplicate' (declared by a_options.h and by b_options.h)");
}

TEST(Registry, AFactoryMustTakeItsSchemasOptionsAndHaveOne) {
  auto make = [](const OtherOptions&, BuildContext&) -> std::shared_ptr<LrSchedule> { return nullptr; };
  const auto errors = errors_of([&] {
    Registry<SchedulerFamily>::instance().add<OtherOptions>("cosine", "x.cc", make);
    Registry<SchedulerFamily>::instance().add<OtherOptions>("test_no_schema", "y.cc", make);
  });
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors[0].find("scheduler factory 'cosine' (x.cc) takes other options than its schema"), std::string::npos)
      << errors[0];
  EXPECT_EQ(errors[1], "duplicate scheduler factory 'cosine' (x.cc)");
  EXPECT_EQ(errors[2], "scheduler factory 'test_no_schema' (y.cc) has no schema");
  EXPECT_NO_THROW(verify_registries());  // every project plugin has its schema and its factory
}

TEST(Registry, UnknownNamesListWhatExists) {
  try {
    Registry<OptimizerFamily>::instance().get("adan");
    FAIL();
  } catch (const RegistryError& e) {
    EXPECT_NE(
        std::string(e.what()).find("unknown optimizer 'adan' (did you mean 'adam'?); available: adam, adamw, sgd"),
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
  ctx.provide(TrainableGroups{ParamGroups{{"a", {w}, 0.5, true}}});
  auto opt = build_component<OptimizerFamily>(spec, ctx);
  ASSERT_EQ(opt->param_groups().size(), 1u);
  EXPECT_DOUBLE_EQ(opt->param_groups()[0].options().get_lr(), 0.25);  // lr x lr_scale
  (w.sum() * 2).backward();
  opt->step();
  EXPECT_TRUE(torch::allclose(w, torch::full({3}, -0.5)));
}

TEST(Schedulers, FactorsFollowTheirFormulas) {
  BuildContext ctx;
  ctx.provide(TrainingLength{110});
  ComponentConfig spec("scheduler", "cosine");
  Field<ComponentConfig>::read(parse_yaml("warmup_steps: 10\nwarmup_start: 0.1\nmin_factor: 0.0\n", "t"), spec,
                               "sched");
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
  ctx.provide(TrainableGroups{ParamGroups{{"a", {a}, 1.0, true}, {"b", {b}, 10.0, true}}});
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
