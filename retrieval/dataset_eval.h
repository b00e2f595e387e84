// A model scored on a dataset's evaluation sets, both directions (drone -> satellite and
// satellite -> drone), per altitude for SUES-200: descriptors of every distinct image, then the
// protocol's metrics. Also the tables in the paper's column order.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "datasets/cross_view_dataset.h"
#include "retrieval/descriptors.h"
#include "retrieval/eval_options.h"
#include "retrieval/evaluator.h"

namespace dul {

struct DirectionResult {
  std::string set;        // "" (University-1652) or the altitude
  std::string direction;  // "drone->satellite" or "satellite->drone"
  EvalReport report;
};

struct SetDescriptors {
  std::string name;
  DescriptorSet drone, satellite;  // every distinct image of the set
  std::vector<size_t> query_drone, gallery_drone, query_satellite, gallery_satellite;  // rows of the above
};

struct DatasetEvalResult;
// One table of several methods (the demo's baselines beside the model), in the paper's columns.
std::string markdown_table(const std::vector<std::pair<std::string, const DatasetEvalResult*>>& methods);

struct DatasetEvalResult {
  std::string metric = "official";  // the metric plugin that scored it (reports say "protocol")
  std::vector<DirectionResult> rows;
  std::vector<SetDescriptors> sets;
  // "<prefix><set/>drone->satellite/R@1" -> percent, for hooks and loggers.
  std::map<std::string, double> flat(const std::string& prefix = "") const;
  nlohmann::json json() const;
  std::string markdown(const std::string& method = "dul") const { return markdown_table({{method, this}}); }
};

// Descriptors of every distinct image of `sets`; the satellites' are taken from `reuse` when
// given (they do not depend on t*: select-t computes them once).
std::vector<SetDescriptors> extract_sets(DiffusionUavLoc& model, CrossViewDataset& data,
                                         const std::vector<EvalSet>& sets, const DatasetEvalOptions& o,
                                         const std::vector<SetDescriptors>* reuse = nullptr);
std::vector<SetDescriptors> extract_sets(Describer& describer, CrossViewDataset& data, const std::vector<EvalSet>& sets,
                                         const DatasetEvalOptions& o,
                                         const std::vector<SetDescriptors>* reuse = nullptr);

// The rows of `s` as a set of their own (a query or gallery list for descriptor files).
DescriptorSet pick_rows(const DescriptorSet& s, const std::vector<size_t>& rows);

// Scores `sets` (default: the dataset's evaluation sets).
DatasetEvalResult evaluate_model(DiffusionUavLoc& model, CrossViewDataset& data, const DatasetEvalOptions& o);
DatasetEvalResult evaluate_model(DiffusionUavLoc& model, CrossViewDataset& data, const std::vector<EvalSet>& sets,
                                 const DatasetEvalOptions& o);

// Metrics of precomputed descriptor sets (baselines use it with their own descriptors), by the
// metric plugin o.metric names.
DatasetEvalResult score_sets(std::vector<SetDescriptors> sets, const DatasetEvalOptions& o);

}  // namespace dul
