// How far a prompt's frame lies from the satellite's, measured against a synthetic world's ground
// truth: for the report only, never read by a stage (the benchmarks have no such truth). The
// reconstruction's cameras are aligned to the true ones by the best similarity (Umeyama, on the
// camera centres matched by image name); what the alignment leaves is the cameras' error, and
// the similarity carries the prompt's turn, scale and offset against the north-up, metric
// satellite. Used for COLMAP's own models and for the simulated ones alike (docs/stage1.md).
#pragma once

#include <nlohmann/json.hpp>

#include "core/formats/colmap_model.h"

namespace dul {

struct FrameVsTruth {
  int cameras = 0;                // matched by name
  double turn_deg = 0;            // the prompt's u axis (image columns) against east, counter-clockwise
  double scale = 1;               // true metres per prompt metre (1: the prompt is metric)
  double offset_m = 0;            // the prompt's centre from the satellite's centre, on the ground
  double center_error_rel = 0;    // camera centres after alignment: RMS error / median distance to the look-at point
  double center_error_m = 0;      // the same, in metres
  double rotation_error_deg = 0;  // median camera orientation error after alignment
  nlohmann::json json() const;
};

// `sidecar`: the prompt's (plane, scale_to_m, center_uv_m); `poses`: the cameras of its cloud's
// frame; `truth`: the known cameras (metric, x east, y north, z up); `satellite_center`: the
// satellite image's centre in the world. Throws Error with fewer than 3 matched cameras.
FrameVsTruth frame_vs_truth(const nlohmann::json& sidecar, const colmap::Model& poses, const colmap::Model& truth,
                            const std::array<double, 2>& satellite_center);

}  // namespace dul
