#include <gtest/gtest.h>

#include <algorithm>

#include "core/config/yaml_io.h"
#include "core/error.h"
#include "experiments/experiment_config.h"
#include "tests/test_util.h"

namespace dul {
namespace {

using test::TempDir;
using test::write_text;

ConfigNode parse(const std::string& yaml) { return parse_yaml(yaml, "test.yaml"); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Experiment, BaseYamlResolvesAndUnknownOverrideFails) {
  ResolvedConfig rc = resolve_experiment(test::source_path("configs/base.yaml"), {"run.threads=2"});
  EXPECT_EQ(rc.config.run.threads, 2);
  std::string yaml = emit_yaml(rc.resolved());
  EXPECT_NE(yaml.find("amsgrad: false"), std::string::npos) << yaml;  // defaults are filled in
  std::string e = error_of([] { resolve_experiment(test::source_path("configs/base.yaml"), {"no.such.key=1"}); });
  EXPECT_NE(e.find("command line (no.such.key=1): unknown key 'no'"), std::string::npos) << e;
  e = error_of([] { resolve_experiment(test::source_path("configs/base.yaml"), {"optim.lrr=1"}); });
  EXPECT_NE(e.find("unknown key 'optim.lrr' (did you mean 'lr'?)"), std::string::npos) << e;
}

// The C++ options are the one source of defaults: base.yaml only restates some of them, with
// the reasons, and must resolve to exactly what an empty config resolves to.
TEST(Experiment, BaseYamlRestatesTheCppDefaultsAndNothingElse) {
  TempDir d;
  write_text(d.file("empty.yaml"), "{}\n");
  const std::string defaults = emit_yaml(resolve_experiment(d.file("empty.yaml"), {}).resolved());
  const std::string base = emit_yaml(resolve_experiment(test::source_path("configs/base.yaml"), {}).resolved());
  EXPECT_EQ(base, defaults);
}

TEST(Experiment, MisspelledKeyInAFileNamesFileLineAndKey) {
  TempDir d;
  std::string text = test::read_text(test::source_path("configs/base.yaml"));
  auto pos = text.find("  seed:");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 7, "  sede:");
  write_text(d.file("bad.yaml"), text);
  int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  std::string e = error_of([&] { resolve_experiment(d.file("bad.yaml"), {}); });
  EXPECT_NE(
      e.find(d.file("bad.yaml") + ":" + std::to_string(line) + ":3: unknown key 'run.sede' (did you mean 'seed'?)"),
      std::string::npos)
      << e;
}

TEST(Components, UnknownTypeListsTheFamily) {
  std::string e = error_of([] {
    ExperimentConfig c;
    read_options(parse("optim: {type: adamww}\n"), c, "");
  });
  EXPECT_NE(e.find("test.yaml:1:15: optim.type: unknown optimizer 'adamww' (did you mean 'adamw'?); available: adam, "
                   "adamw, sgd"),
            std::string::npos)
      << e;
}

TEST(Components, KeysAreCheckedAgainstThePluginSchema) {
  ExperimentConfig c;
  read_options(parse("optim: sgd\nsched: {type: step, step_size: 10}\n"), c, "");
  EXPECT_EQ(c.optim.type, "sgd");
  std::string e = error_of([] {
    ExperimentConfig c2;
    read_options(parse("optim: {type: sgd, betas: [0.9, 0.99]}\n"), c2, "");
  });
  EXPECT_NE(e.find("unknown key 'optim.betas'"), std::string::npos) << e;
  e = error_of([] {
    ExperimentConfig c3;
    read_options(parse("sched: {type: step, gamma: -1}\n"), c3, "");
  });
  EXPECT_NE(e.find("test.yaml:1:28: sched.gamma: must be > 0, got -1"), std::string::npos) << e;
  e = error_of([] {
    ExperimentConfig c4;
    read_options(parse("optim: none\n"), c4, "");
  });
  EXPECT_NE(e.find("cannot be 'none'"), std::string::npos) << e;
}

}  // namespace
}  // namespace dul
