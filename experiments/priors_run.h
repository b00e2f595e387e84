// `dul priors`: every UAV image's edge, semantic and depth maps, written in the priors layout
// (docs/datasets.md). Resumable: an image whose maps all exist is skipped, every write is
// atomic. Identical images listed twice (a test place's query and gallery copies) are computed
// once and linked. Parallel over images, shardable, with a progress bar and a summary.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/config/component.h"
#include "core/config/fields.h"

namespace dul {

struct PriorsConfig {
  ComponentConfig edge{"prior", "canny", true};
  ComponentConfig semantic{"prior", "segment_classical", true};
  ComponentConfig depth{"prior", "ground_plane", true};
  template <class V>
  void visit(V& v) {
    v("edge", edge, "edge map source (canny, import, none)");
    v("semantic", semantic, "semantic mask source (segment_classical, torchscript, import, ground_truth, none)");
    v("depth", depth, "relative depth source (torchscript, import, geometry, ground_truth, ground_plane, none)");
  }
};

struct PriorsJob {
  std::string image, rel, root, place;
  int altitude = 0;
};

struct PriorsRunOptions {
  std::string out;
  int shard = 0, shards = 1;
  int jobs = 0;
};

struct PriorsSummary {
  int images = 0, computed = 0, linked = 0, skipped = 0, failed = 0;
  std::array<int, 3> written{0, 0, 0}, unavailable{0, 0, 0};
  double seconds = 0;
  std::vector<std::string> errors;
};

// Every drone image a dataset lists (training and evaluation), each once.
std::vector<PriorsJob> dataset_prior_jobs(const ComponentConfig& data);
// Every image under a folder (recursively), rel to it.
std::vector<PriorsJob> folder_prior_jobs(const std::string& dir);

PriorsSummary run_priors(const std::vector<PriorsJob>& jobs, const PriorsConfig& cfg, const PriorsRunOptions& o);
std::string format_summary(const PriorsSummary& s);

}  // namespace dul
