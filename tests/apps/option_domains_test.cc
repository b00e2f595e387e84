// Every numeric option of every registered plugin, set out of its domain: inf and nan are
// rejected when the config is read; 0 and -1 are either rejected then (ConfigError, with the
// key) or accepted and the plugin still builds or fails with a dul error that says why. A
// crash, a hang or a bare torch / std exception at build is a failure naming plugin and key.
// Each build runs in a child process, so one crash does not hide the others.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/config/loader.h"
#include "core/error.h"
#include "core/optim/optimizer.h"
#include "core/optim/scheduler.h"
#include "core/prior_kinds.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "core/train/hook.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/synthetic/world.h"
#include "geometry/renderer.h"
#include "losses/loss.h"
#include "modules/module_family.h"
#include "priors/prior_source.h"
#include "retrieval/metric_family.h"
#include "retrieval/metrics.h"
#include "tests/test_util.h"

namespace dul {
namespace {

// `base` with {key: value} set along the dotted path.
ConfigNode options_with(ConfigNode root, const std::string& dotted, const std::string& value) {
  ConfigNode* at = &root;
  size_t from = 0;
  for (size_t dot; (dot = dotted.find('.', from)) != std::string::npos; from = dot + 1) {
    const std::string key = dotted.substr(from, dot - from);
    ConfigNode* next = at->find(key);
    at = next ? next : &at->set(key, ConfigNode::map(SourceLoc{"test", 1, 1}));
  }
  at->set(dotted.substr(from), ConfigNode::scalar(value, false, SourceLoc{"test", 1, 1}));
  return root;
}

ConfigNode map_of(const std::vector<std::pair<std::string, std::string>>& kv) {
  ConfigNode m = ConfigNode::map(SourceLoc{"test", 1, 1});
  for (const auto& [k, v] : kv) m.set(k, ConfigNode::scalar(v, true, SourceLoc{"test", 1, 1}));
  return m;
}

// What a plugin needs besides the key under test (its required paths), so that the value
// under test is what decides; the datasets read real tiny worlds.
struct Bases {
  test::TempDir dir;
  std::string u1652 = dir.file("u1652"), sues = dir.file("sues");
  Bases() {
    for (const auto& [format, root] : {std::pair{"university1652", u1652}, std::pair{"sues200", sues}}) {
      synth::SynthOptions o = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
      o.format = format;
      synth::write_world(o, root);
    }
  }
  ConfigNode operator()(const std::string& family, const std::string& plugin) const {
    if (family == "dataset") return map_of({{"root", plugin == "sues200" ? sues : u1652}});
    if (family == "prior" && plugin == "geometry") return map_of({{"work_root", dir.file("work")}});
    if (family == "prior" && plugin == "torchscript") return map_of({{"model", dir.file("absent.pt")}});
    if (family == "prior" && plugin == "import") return map_of({{"root", dir.file("absent")}});
    return ConfigNode::map(SourceLoc{"test", 1, 1});
  }
};

template <class F>
void build_with(const std::string& plugin, const ConfigNode& options, BuildContext& ctx) {
  Registry<F>::instance().get(plugin).make(options, "opt", ctx);
}

// How each family is built here, with what its build context needs.
using Builder = std::function<void(const std::string&, const ConfigNode&)>;
std::map<std::string, Builder> builders() {
  std::map<std::string, Builder> b;
  b["module"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    build_with<ModuleFamily>(p, o, ctx);
  };
  b["loss"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    build_with<LossFamily>(p, o, ctx);
  };
  b["dataset"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    build_with<DatasetFamily>(p, o, ctx);
  };
  b["renderer"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    build_with<RendererFamily>(p, o, ctx);
  };
  b["prior"] = [](const std::string& p, const ConfigNode& o) {
    // A source serves some kinds only: the first kind it accepts.
    for (int kind : {kPriorEdge, kPriorSemantic, kPriorDepth}) {
      BuildContext ctx;
      ctx.provide(PriorKindWanted{kind});
      try {
        build_with<PriorFamily>(p, o, ctx);
        return;
      } catch (const ConfigError&) {
        throw;
      } catch (const Error&) {
        if (kind == kPriorDepth) throw;
      }
    }
  };
  b["optimizer"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    ctx.provide(TrainableGroups{ParamGroups{{"w", {torch::zeros({2}, torch::requires_grad())}, 1.0, true}}});
    build_with<OptimizerFamily>(p, o, ctx);
  };
  b["scheduler"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    ctx.provide(TrainingLength{100});
    build_with<SchedulerFamily>(p, o, ctx);
  };
  b["hook"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    build_with<HookFamily>(p, o, ctx);
  };
  b["metric"] = [](const std::string& p, const ConfigNode& o) {
    BuildContext ctx;
    build_with<MetricFamily>(p, o, ctx);
  };
  return b;
}

// In a child: 0 rejected at resolve, 1 built, 2 a dul error at build, 3 another exception.
int try_in_child(const Builder& build, const PluginInfo& plugin, const ConfigNode& options, std::string& what) {
  int fds[2];
  if (::pipe(fds) != 0) return -1;
  std::fflush(stdout);  // else the child's exit writes the parent's buffered output again
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::alarm(60);
    rlimit mem{4ull << 30, 4ull << 30};
    ::setrlimit(RLIMIT_AS, &mem);
    at::set_num_threads(1);
    auto report = [&](int code, const std::string& msg) {
      (void)!::write(fds[1], msg.data(), msg.size());
      ::_exit(code);
    };
    try {
      plugin.resolve(options, "opt");
    } catch (const ConfigError& e) {
      report(0, e.what());
    } catch (const std::exception& e) {
      report(3, std::string("resolve: ") + e.what());
    }
    try {
      build(plugin.name, options);
    } catch (const Error& e) {
      report(2, e.what());
    } catch (const std::exception& e) {
      report(3, e.what());
    }
    report(1, "");
  }
  ::close(fds[1]);
  char buf[512];
  ssize_t n;
  what.clear();
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) what.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    what = std::string("killed by signal ") + ::strsignal(WTERMSIG(status));
    return -1;
  }
  return WEXITSTATUS(status);
}

TEST(OptionDomains, NonFiniteNumbersAreRejectedWhenTheConfigIsRead) {
  int checked = 0;
  for (const auto& [family_name, doc] : family_docs()) {
    const PluginFamily* family = find_family(family_name);
    if (!family) continue;
    for (const PluginInfo* p : family->plugins())
      for (const KeyDoc& k : p->schema()) {
        if (k.type != "float") continue;
        for (const std::string v : {".inf", "-.inf", ".nan", "1e999"}) {
          EXPECT_THROW(p->resolve(options_with(ConfigNode::map(), k.path, v), "opt"), ConfigError)
              << family_name << "/" << p->name << "." << k.path << "=" << v;
          ++checked;
        }
      }
  }
  EXPECT_GT(checked, 100);
}

TEST(OptionDomains, ZeroAndMinusOneAreRejectedOrBuildCleanly) {
  const auto build = builders();
  const Bases base;
  std::vector<std::string> failures;
  int rejected = 0, built = 0, refused_at_build = 0;
  for (const auto& [family_name, doc] : family_docs()) {
    const PluginFamily* family = find_family(family_name);
    if (!family) continue;
    ASSERT_TRUE(build.count(family_name)) << "no builder for family " << family_name;
    for (const PluginInfo* p : family->plugins())
      for (const KeyDoc& k : p->schema()) {
        if (k.type != "float" && k.type != "int") continue;
        for (const std::string v : {"0", "-1"}) {
          std::string what;
          const int r =
              try_in_child(build.at(family_name), *p, options_with(base(family_name, p->name), k.path, v), what);
          const std::string where = family_name + "/" + p->name + "." + k.path + "=" + v;
          if (r == 0) {
            ++rejected;
            const std::string leaf = k.path.substr(k.path.rfind('.') + 1);
            if (what.find(leaf) == std::string::npos)
              failures.push_back(where + ": rejected for another reason: " + what);
          } else if (r == 1) {
            ++built;
            if (std::getenv("DUL_LIST_ACCEPTED")) std::printf("accepted %s\n", where.c_str());
          } else if (r == 2)
            ++refused_at_build;
          else
            failures.push_back(where + ": " + what);
        }
      }
  }
  std::string all;
  for (const auto& f : failures) all += "\n  " + f;
  EXPECT_TRUE(failures.empty()) << failures.size() << " options crash or fail without a clear error:" << all;
  std::printf("option domains: %d rejected when read, %d built, %d refused at build\n", rejected, built,
              refused_at_build);
}

}  // namespace
}  // namespace dul
