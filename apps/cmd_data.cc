// dul data check --config CFG.yaml [overrides] | --root DIR --format university1652|sues200
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_data.h"
#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/data_check.h"
#include "experiments/experiment_config.h"

namespace dul::apps {

Runner setup_data(CLI::App& sub) {
  struct Args {
    std::string config, root, format = "university1652", priors_root, prompts_root;
    std::vector<std::string> overrides;
    bool quick = false;
    int jobs = 0;
  };
  auto a = std::make_shared<Args>();
  sub.require_subcommand(1, 1);
  CLI::App* check = sub.add_subcommand("check", "counts per split, view and altitude; validates every file");
  check->add_option("--config", a->config, "experiment config whose `data:` section names the dataset");
  check->add_option("--root", a->root, "dataset root (instead of --config)");
  check->add_option("--format", a->format, "with --root: university1652 or sues200")->capture_default_str();
  check->add_option("--priors-root", a->priors_root, "with --root: also check these priors");
  check->add_option("--prompts-root", a->prompts_root, "with --root: also check these prompts");
  check->add_flag("--quick", a->quick, "check file markers only, without decoding every image");
  check->add_option("--jobs", a->jobs, "threads (0: every core)");
  check->add_option("overrides", a->overrides, "with --config: dotted overrides");
  return [a] {
    ComponentConfig spec("dataset", a->format);
    if (!a->config.empty()) {
      ResolvedConfig rc = resolve_experiment(a->config, a->overrides);
      spec = rc.config.data;
      if (!spec.enabled()) throw Error(a->config + ": the config has no `data:` section");
    } else {
      if (a->root.empty()) throw Error("dul data check: give --config or --root");
      ConfigNode n = ConfigNode::map(SourceLoc{"command line", 0, 0});
      n.set("type", ConfigNode::scalar(a->format));
      n.set("root", ConfigNode::scalar(a->root, true));
      if (!a->priors_root.empty()) n.set("priors_root", ConfigNode::scalar(a->priors_root, true));
      if (!a->prompts_root.empty()) n.set("prompts_root", ConfigNode::scalar(a->prompts_root, true));
      Field<ComponentConfig>::read(n, spec, "data");
    }
    BuildContext ctx;
    auto ds = build_component<DatasetFamily>(spec, ctx);
    DataCheckOptions o;
    o.decode = !a->quick;
    o.jobs = a->jobs;
    DataCheckReport rep = check_dataset(*ds, o);
    fmt::print("{} dataset at {}\n{}", ds->format(), ds->options().root, format_report(rep));
    return rep.errors.empty() ? 0 : 1;
  };
}

const CommandSetup kDataSetup("data", setup_data, Reach::LiteToo);

}  // namespace dul::apps
