// `dul render-dataset`: the visual prompts of a whole benchmark, one per place (and altitude
// for SUES-200), written to the prompts layout of docs/datasets.md. Resumable (a place with both
// its PNG and its sidecar is skipped; every write is atomic), shardable (--shard i/N), parallel
// over places, with a summary of the paths taken.
//
// Geometry per place, by source:
//   reconstructed (what auto takes where the dataset is a synthetic world, synthetic/<id>/sparse):
//     the world's known cameras and depth as a reconstruction gives them, in a frame of their own
//     with pose errors (datasets/synthetic/simulated_reconstruction.h): the benchmarks' condition;
//   synthetic: the known poses and metric depth in the world's own frame (north-up, metric,
//     framed on the satellite): an upper bound no benchmark gives;
//   colmap (what auto takes elsewhere): COLMAP on the place's images, with the depth priors of
//     priors_root for depth fusion.
// Where the ground truth exists, each sidecar's `evaluation_only` records the prompt's frame
// against the satellite (geometry/frame_vs_truth.h); no stage reads it.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/config/component.h"
#include "core/config/fields.h"

namespace dul {

enum class GeometrySource { Auto, Colmap, Synthetic, Reconstructed };
const EnumTable<GeometrySource>& enum_table(GeometrySource);

struct RenderDatasetOptions {
  std::string out;   // prompts root
  std::string work;  // "" : <out>/.work
  GeometrySource source = GeometrySource::Auto;
  int shard = 0, shards = 1;
  int jobs = 1;
  bool debug = false;
  bool keep_geometry = false;  // keep each place's cloud and poses in <work>/<key>/geometry/ (for the geometry prior)
  // Reconstruct from synthetic/<id>[/<h>]/<views_folder>/ where a place has it (the same views,
  // rendered larger for structure from motion: datasets/synthetic/stage1_views.h); "": the images.
  std::string views_folder;
};

struct RenderDatasetSummary {
  int places = 0, rendered = 0, skipped = 0, failed = 0;
  std::map<std::string, int> paths;    // "ortho_layered", "perspective"
  std::map<std::string, int> reasons;  // fallback reasons and failures
  std::vector<nlohmann::json> frames;  // per place with ground truth: {"place", frame_vs_truth}
  double seconds = 0;
};

// `data`: a dataset component (university1652 or sues200); `renderer`: a renderer component.
RenderDatasetSummary render_dataset(const ComponentConfig& data, const ComponentConfig& renderer,
                                    const RenderDatasetOptions& o);
std::string format_summary(const RenderDatasetSummary& s);
// The quantiles of the frames' turn, scale, offset and camera errors (RenderDatasetSummary::frames).
std::string format_frames(const std::vector<nlohmann::json>& frames);

}  // namespace dul
