// `dul data check`: the counts of a dataset per split, view and altitude, and a validation of
// every file it lists (images decoded, priors and prompts checked against their images).
#pragma once

#include <string>
#include <vector>

#include "datasets/cross_view_dataset.h"

namespace dul {

struct DataCheckOptions {
  bool decode = true;  // decode every image (else only check markers)
  int jobs = 0;        // threads (0: every core)
};

struct CountRow {
  std::string split, view;
  int altitude = 0;
  int64_t images = 0, places = 0, empty_places = 0;
};

struct DataCheckReport {
  std::vector<CountRow> rows;
  std::vector<std::string> notes;   // e.g. a split that is absent
  std::vector<std::string> errors;  // one per bad file, each naming it
  int64_t files_checked = 0;
};

DataCheckReport check_dataset(CrossViewDataset& ds, const DataCheckOptions& opts);
std::string format_report(const DataCheckReport& r);

}  // namespace dul
