// `dul render-dataset`: the visual prompts of a whole benchmark, one per place (and altitude
// for SUES-200), written to the prompts layout of docs/datasets.md. Resumable (a place with both
// its PNG and its sidecar is skipped; every write is atomic), shardable (--shard i/N), parallel
// over places, with a summary of the paths taken.
//
// Geometry per place: the synthetic world's known poses and metric depth when the dataset
// carries them (synthetic/<id>/sparse) and the source is auto; otherwise COLMAP on the place's
// images, with the depth priors of priors_root for depth fusion.
#pragma once

#include <map>
#include <string>

#include "core/config/component.h"
#include "core/config/fields.h"

namespace dul {

enum class GeometrySource { Auto, Colmap, Synthetic };
const EnumTable<GeometrySource>& enum_table(GeometrySource);

struct RenderDatasetOptions {
  std::string out;          // prompts root
  std::string work;         // "" : <out>/.work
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
  double seconds = 0;
};

// `data`: a dataset component (university1652 or sues200); `renderer`: a renderer component.
RenderDatasetSummary render_dataset(const ComponentConfig& data, const ComponentConfig& renderer,
                                    const RenderDatasetOptions& o);
std::string format_summary(const RenderDatasetSummary& s);

}  // namespace dul
