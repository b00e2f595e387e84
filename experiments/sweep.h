// `dul sweep experiments/<name>.yaml`: ablations and comparisons. Each variant is a training
// config (the sweep's, or its own) plus overrides; it is trained and evaluated, and its
// metrics.json marks it finished, so a rerun skips finished variants and resumes an interrupted
// one from its last checkpoint. The results: <out>/results.md and results.csv (the paper's
// columns, one row per variant and set) and <out>/chart.png (a bar chart of one metric).
//
// With `synthetic_world`, the sweep makes its own data as `dul demo` does, under <out>/data/;
// variants whose `render:` or `priors:` sections differ get their own prompts or priors.
#pragma once

#include <string>
#include <vector>

#include "core/config/fields.h"

namespace dul {

struct SweepVariant {
  std::string name;
  std::string config;                  // "" : the sweep's config; else a path (relative to the sweep file) or builtin:
  std::vector<std::string> overrides;  // after the sweep's own overrides
  std::string note;                    // what the variant changes, for the table
  template <class V>
  void visit(V& v) {
    v("name", name, "the variant's name (its folder and table row)");
    v("config", config, "its training config (default: the sweep's config)");
    v("overrides", overrides, "dotted overrides, e.g. losses.swt=none");
    v("note", note, "what it changes, shown in the table");
  }
};

struct SweepOptions {
  std::string name;
  std::string config;           // training config of every variant without its own
  std::string synthetic_world;  // "" or a synth options file: prepare the demo's data
  std::string output_dir = "runs/sweeps";
  std::vector<std::string> overrides;  // every variant
  std::vector<SweepVariant> variants;
  std::string chart = "drone->satellite/R@1";
  template <class V>
  void visit(V& v) {
    v("name", name, "sweep name: results go to <output_dir>/<name>/");
    v("config", config, "training config of the variants (relative to this file, or builtin:...)");
    v("synthetic_world", synthetic_world,
      "synth options file: make the synthetic world, priors and prompts as dul demo does");
    v("output_dir", output_dir, "folder of the sweeps (relative to the working directory)");
    v("overrides", overrides, "dotted overrides applied to every variant");
    v("variants", variants, "the variants, in table order");
    v("chart", chart, "the metric of the bar chart, e.g. drone->satellite/R@1");
  }
  void validate() const;
};

struct SweepRunOptions {
  std::string out;                     // "" : <output_dir>/<name>
  std::vector<std::string> only;       // run only these variants (the table still lists every finished one)
  std::vector<std::string> overrides;  // command line, after everything else
  int jobs = 0;
};

// Returns the number of variants that are finished.
int run_sweep(const std::string& sweep_file, const SweepRunOptions& o);

}  // namespace dul
