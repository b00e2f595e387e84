// dul priors --dataset ROOT --format F --out PRIORS_ROOT [--shard i/N] [--jobs K] [--config CFG] [overrides]
// dul priors --images DIR --out DIR
#include <tuple>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_priors.h"
#include "apps/shard_option.h"
#include "core/train/signals.h"
#include "experiments/experiment_config.h"
#include "experiments/priors_run.h"

namespace dul::apps {

Runner setup_priors(CLI::App& sub) {
  struct Args {
    std::string dataset, images, format = "university1652", out, config, shard = "0/1";
    int jobs = 0;
    std::vector<std::string> overrides;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("--dataset", a->dataset, "dataset root (official layout)");
  sub.add_option("--images", a->images, "a loose folder of images instead of a dataset");
  sub.add_option("--format", a->format, "with --dataset: university1652 or sues200")->capture_default_str();
  sub.add_option("--out", a->out, "priors root to write")->required();
  sub.add_option("--shard", a->shard, "this shard of the images, i/N")->capture_default_str();
  sub.add_option("--jobs", a->jobs, "images processed in parallel (0: every core)");
  sub.add_option("--config", a->config, "experiment config; its `priors:` section picks the sources");
  sub.add_option("overrides", a->overrides, "dotted overrides, e.g. priors.depth.type=ground_truth");
  return [a] {
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    ResolvedConfig rc = resolve_experiment(a->config.empty() ? "builtin:configs/base.yaml" : a->config, a->overrides);
    std::vector<PriorsJob> jobs;
    if (!a->dataset.empty()) {
      ConfigNode n = ConfigNode::map(SourceLoc{"command line", 0, 0});
      n.set("type", ConfigNode::scalar(a->format));
      n.set("root", ConfigNode::scalar(a->dataset, true));
      ComponentConfig data("dataset", a->format);
      Field<ComponentConfig>::read(n, data, "data");
      jobs = dataset_prior_jobs(data);
    } else if (!a->images.empty()) {
      jobs = folder_prior_jobs(a->images);
    } else {
      throw Error("dul priors: give --dataset ROOT or --images DIR");
    }
    PriorsRunOptions o;
    o.out = a->out;
    o.jobs = a->jobs;
    std::tie(o.shard, o.shards) = parse_shard(a->shard);
    const PriorsSummary s = run_priors(jobs, rc.config.priors, o);
    fmt::print("{}", format_summary(s));
    return s.failed == 0 ? 0 : 1;
  };
}

const CommandSetup kPriorsSetup("priors", setup_priors, Reach::TorchOnly);

}  // namespace dul::apps
