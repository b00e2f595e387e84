// dul sweep SWEEP.yaml [key=value ...] [--only NAME ...] [--out DIR]: train and evaluate each
// variant of a sweep (finished ones are skipped, an interrupted one resumes), then the table
// (markdown, CSV) and the bar chart (experiments/sweep.h).
#include <CLI/CLI.hpp>

#include "apps/cmd_sweep.h"
#include "core/train/signals.h"
#include "experiments/sweep.h"

namespace dul::apps {

Runner setup_sweep(CLI::App& sub) {
  struct Args {
    std::string file;
    SweepRunOptions o;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("sweep", a->file, "the sweep file, e.g. experiments/ablation_synthetic.yaml")->required();
  sub.add_option("overrides", a->o.overrides, "dotted overrides applied to every variant, e.g. train.epochs=1");
  sub.add_option("--only", a->o.only, "run only these variants");
  sub.add_option("--out", a->o.out, "output folder (default: <output_dir>/<name>)");
  sub.add_option("--jobs", a->o.jobs,
                 "places / images processed in parallel when making synthetic data (0: every core)");
  return [a] {
    install_stop_handlers();  // a signal stops it after the running variant's checkpoint: exit 128+N
    return run_sweep(a->file, a->o) > 0 ? 0 : 1;
  };
}

const CommandSetup kSweepSetup("sweep", setup_sweep, Reach::TorchOnly);

}  // namespace dul::apps
