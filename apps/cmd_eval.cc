// dul eval [CFG.yaml] [key=value ...] --checkpoint CKPT | --bundle DIR [--json OUT] [--out DIR]
//   [--metric NAME] [--split eval|val] [--no-report]
// Descriptors of the dataset's evaluation sets (both directions; SUES-200 per altitude), the
// metric plugin's numbers (eval.metric: official by default), metrics.json and metrics.md (the
// paper's column order) and the visual report in --out (default: <run>/eval/<checkpoint>/, or <bundle>/eval/).
#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_eval.h"
#include "apps/model_source.h"
#include "apps/plugin_option.h"
#include "core/io/atomic_file.h"
#include "core/io/folder_lock.h"
#include "core/runtime/log.h"
#include "core/train/signals.h"
#include "experiments/contrastive_task.h"
#include "retrieval/dataset_eval.h"
#include "retrieval/report.h"

namespace fs = std::filesystem;

namespace dul::apps {

Runner setup_eval(CLI::App& sub) {
  struct Args {
    ModelSourceArgs src;
    std::string json, out, metric, split = "eval";
    bool no_report = false;
    int64_t report_queries = 8;
  };
  auto a = std::make_shared<Args>();
  add_model_source(sub, a->src);
  sub.add_option("--json", a->json, "also write the metrics JSON here");
  sub.add_option("--out", a->out, "output folder (default: <run>/eval/<checkpoint>, or <bundle>/eval)");
  sub.add_option(
         "--metric,--protocol", a->metric,
         "the metric plugin, with its defaults: official, sample4geo or any `dul plugins --family metric` lists "
         "(default: the config's eval.metric; its keys: eval.metric.KEY=VALUE)")
      ->check(registered_plugin("metric"));
  sub.add_option("--split", a->split,
                 "eval (the benchmark's evaluation sets) or val (the held-out places, data.val_places)")
      ->capture_default_str();
  sub.add_flag("--no-report", a->no_report, "skip the visual report");
  sub.add_option("--report-queries", a->report_queries, "queries in the visual report")->capture_default_str();
  return [a] {
    install_stop_handlers();  // a signal stops it between units of work: exit 128+N, what is done kept
    // --metric replaces the config's metric (its keys back to the defaults), before the overrides
    // typed after it, so that eval.metric.KEY=VALUE applies to the metric named.
    ModelSourceArgs src = a->src;
    if (!a->metric.empty()) {
      const auto first_override = std::find_if(src.positional.begin(), src.positional.end(),
                                               [](const std::string& p) { return p.find('=') != std::string::npos; });
      src.positional.insert(first_override, "eval.metric=" + a->metric);
    }
    LoadedModel m = load_model_source(src);
    const DatasetEvalOptions& o = m.config.config.eval;
    auto data = dataset_of(m.config.config);
    const auto& sets = sets_of_split(*data, a->split);
    // The output folder is made (and locked) before the work: one that cannot be made fails now.
    const std::string out = a->out.empty() ? default_output_dir(src, m, "eval") : a->out;
    const FolderLock lock = FolderLock::acquire(out, "dul eval");
    // A contrastive baseline's run (task: contrastive) is scored through its own describer.
    const bool contrastive = m.config.config.task == TaskKind::Contrastive;
    const DatasetEvalResult r =
        contrastive
            ? score_sets(extract_sets(*load_contrastive_describer(m.config.config, m.checkpoint), *data, sets, o), o)
            : evaluate_model(m.model, *data, sets, o);
    const std::string md = r.markdown(contrastive ? "contrastive baseline" : "dul");
    write_file_atomic((fs::path(out) / "metrics.json").string(), r.json().dump(2) + "\n");
    write_file_atomic((fs::path(out) / "metrics.md").string(), md);
    if (!a->json.empty()) write_file_atomic(a->json, r.json().dump(2) + "\n");
    fmt::print("{}\n", md);
    if (!a->no_report && !contrastive) {  // the report shows the method's own maps
      ReportOptions ro;
      ro.queries = a->report_queries;
      ro.title = "dul eval: " + (src.bundle.empty() ? m.checkpoint : src.bundle);
      const std::string html = write_report((fs::path(out) / "report").string(), r, m.model, *data, sets, ro);
      fmt::print("report: {}\n", html);
    }
    fmt::print("metrics: {}\n", (fs::path(out) / "metrics.json").string());
    return 0;
  };
}

const CommandSetup kEvalSetup("eval", setup_eval, Reach::TorchOnly);

}  // namespace dul::apps
