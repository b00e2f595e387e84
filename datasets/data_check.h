// `dul data check`: the counts of a dataset per split, view and altitude, and a validation of
// every file it lists (images decoded, priors and prompts checked against their images).
#pragma once

#include <string>
#include <vector>

#include "datasets/cross_view_dataset.h"

namespace dul {

struct DataCheckOptions {
  bool decode = true;       // decode every image (else only check markers)
  bool prior_sizes = true;  // decode each prior and its image to compare their sizes
  bool test_split = true;   // the test split's files too (training checks only its own)
  bool progress = true;
  int jobs = 0;  // threads (0: every core)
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

// The check `dul train` runs before its first step: every training file exists and carries its
// format's markers (no decoding). With on_bad_sample: error it throws FormatError naming the
// files; with skip it logs every one and returns their count (the loader then drops them).
int64_t check_training_files(CrossViewDataset& ds, int jobs);
std::string format_report(const DataCheckReport& r);

}  // namespace dul
