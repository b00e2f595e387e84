// Visual reports of an evaluation: per query a top-K grid (the UAV image, its visual prompt,
// then the K best satellites framed green when they show the query's place, red otherwise),
// response heatmaps (where the ControlNet responds on the UAV image; where the query's
// predicted latent agrees with its best satellite's, per location of the latent), and
// report.html linking the metric table and the images.
#pragma once

#include <string>

#include "retrieval/dataset_eval.h"

namespace dul {

struct ReportOptions {
  int64_t top_k = 5;
  int64_t queries = 8;  // grids for this many drone queries (evenly spaced) of the first set
  int tile = 160;       // px per image in the grids
  std::string title = "dul evaluation";
  std::string table_markdown;  // the metric table; empty: the result's own
};

// Writes <dir>/report.html, <dir>/topk_<i>.png and <dir>/heatmap_<i>.png; returns report.html's
// path. `sets` are the evaluation sets `r` was computed from.
std::string write_report(const std::string& dir, const DatasetEvalResult& r, DiffusionUavLoc& model,
                         CrossViewDataset& data, const std::vector<EvalSet>& sets, const ReportOptions& o);

}  // namespace dul
