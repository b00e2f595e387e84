// dul demo [--out DIR] [--colmap] [key=value ...]: the method end to end on the embedded
// synthetic world (experiments/demo.h). Exit 0 when the trained model beats every baseline on
// R@1 in both directions, 3 when it does not (the table says by how much), 1 on an error, 128+N
// when a signal N stopped its training (a rerun resumes from the checkpoint).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_demo.h"
#include "core/runtime/log.h"
#include "core/train/signals.h"
#include "experiments/demo.h"

namespace dul::apps {

Runner setup_demo(CLI::App& sub) {
  auto o = std::make_shared<DemoOptions>();
  sub.add_option("overrides", o->overrides, "dotted overrides of the training config, e.g. train.epochs=2");
  sub.add_option("--out", o->out, "output folder (resumable: finished stages are kept)")->capture_default_str();
  sub.add_option("--config", o->config, "training config")->capture_default_str();
  sub.add_option("--synth", o->synth, "synthetic world options")->capture_default_str();
  sub.add_flag("--colmap", o->colmap,
               "stage 1 from COLMAP reconstructions of each place (slower; the fallback takes over where it fails)");
  sub.add_option("--colmap-view-size", o->colmap_view_size,
                 "with --colmap: px of the views COLMAP reconstructs from, rendered again from the same cameras (0: "
                 "the world's own)")
      ->capture_default_str();
  sub.add_option("--jobs", o->jobs, "places / images processed in parallel (0: every core)");
  return [o] {
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    const DemoOutcome r = run_demo(*o);
    if (r.signal) return 128 + r.signal;
    if (r.beats_baselines) {
      fmt::print("the trained model beats every baseline on R@1 in both directions\n");
      return 0;
    }
    spdlog::error("demo: the trained model does not beat every baseline on R@1 in both directions");
    return 3;
  };
}

const CommandSetup kDemoSetup("demo", setup_demo, Reach::TorchOnly);

}  // namespace dul::apps
