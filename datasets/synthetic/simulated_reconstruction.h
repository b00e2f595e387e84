// What a COLMAP reconstruction of a place gives stage 1, made from the world's known cameras, so
// that the demo's default measures the benchmarks' condition without COLMAP's minutes per place
// (docs/stage1.md, "The reconstruction's frame"). A reconstruction knows no north, no metre and
// no origin: the cameras are put in a frame of their own (a uniformly random rotation, a scale
// and an offset), and each carries a pose error of the size COLMAP's own models of this world
// have (measured: docs/stage1.md). The depth maps stand for a dense reconstruction's, in the
// model's units. Stage 1 then takes the path a COLMAP model takes: plane fit, scale from the
// assumed altitude, in-plane axes from the model's own x axis.
#pragma once

#include <array>
#include <cstdint>

#include "core/config/fields.h"
#include "core/formats/colmap_model.h"

namespace dul::synth {

struct ReconstructionSimOptions {
  // Each camera's orientation error (deg, per axis) and centre error (per axis, as a fraction of
  // the cameras' median distance to the point they look at), after the best similarity.
  // Defaults: COLMAP's own models of the demo world's places (docs/stage1.md: median camera
  // centre error 0.26% of the orbit's radius, median orientation error 0.10 deg, over 19 places).
  double rotation_sigma_deg = 0.06;
  double center_sigma = 0.0012;
  // Some places reconstruct worse than others: both sigmas times exp(N(0, severity_sigma)) per
  // place, the tail COLMAP's errors have (its 90th percentile is 2-2.4x its median).
  double severity_sigma = 0.6;
  // The model's arbitrary scale: log-uniform in [1 / max_scale, max_scale] units per metre.
  double max_scale = 10;

  template <class V>
  void visit(V& v) {
    v("rotation_sigma_deg", rotation_sigma_deg, "each camera's orientation error per axis (deg)");
    v("center_sigma", center_sigma,
      "each camera centre's error per axis, as a fraction of the cameras' median distance to their look-at point");
    v("severity_sigma", severity_sigma, "per place, both errors times exp of a normal draw with this sigma");
    v("max_scale", max_scale, "the model's scale is log-uniform in [1 / max_scale, max_scale] units per metre");
  }
  void validate() const {
    require(rotation_sigma_deg >= 0 && rotation_sigma_deg <= 30, "rotation_sigma_deg", "must lie in [0, 30], got {}",
            rotation_sigma_deg);
    require(center_sigma >= 0 && center_sigma <= 0.5, "center_sigma", "must lie in [0, 0.5], got {}", center_sigma);
    require(severity_sigma >= 0 && severity_sigma <= 3, "severity_sigma", "must lie in [0, 3], got {}", severity_sigma);
    require(max_scale >= 1 && max_scale <= 1000, "max_scale", "must lie in [1, 1000], got {}", max_scale);
  }
};

struct SimulatedReconstruction {
  colmap::Model model;                                        // the cameras in the reconstruction's frame
  double scale = 1;                                           // model units per metre
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // world -> model: X' = scale R X + t
  std::array<double, 3> translation{0, 0, 0};
};

// `truth`: the place's known cameras (metric, north-aligned). The same seed gives the same frame.
SimulatedReconstruction simulate_reconstruction(const colmap::Model& truth, const ReconstructionSimOptions& o,
                                                uint64_t seed);

}  // namespace dul::synth
