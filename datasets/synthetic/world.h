// `dul synth`: a seeded procedural cross-view world written in a benchmark's official layout
// (University-1652 or SUES-200), with ground truth beside it under <out>/synthetic/:
//
//   synthetic/manifest.json              format, seed, resolved options, ids per split
//   synthetic/<id>/scene.json            the place: buildings, extent, satellite footprint
//   synthetic/<id>/cloud.ply             coloured point cloud of the scene (when enabled)
//   synthetic/<id>[/<h>]/sparse/         COLMAP text model of the drone views (cameras, images)
//   synthetic/<id>[/<h>]/depth/<stem>.png      16-bit depth along the optical axis, 1 unit = 1 cm
//   synthetic/<id>[/<h>]/semantics/<stem>.png  8-bit labels (0 ground, 1 road, 2 wall, 3 roof,
//                                              4 tree, 5 water, 255 sky)
//
// The world frame is metric: x east, y north, z up, origin at the detailed area's corner.
#pragma once

#include <string>
#include <vector>

#include "core/config/fields.h"
#include "datasets/synthetic/render.h"
#include "datasets/synthetic/scene.h"
#include "datasets/synthetic/simulated_reconstruction.h"

namespace dul::synth {

struct SynthOptions {
  std::string format = "university1652";  // university1652 | sues200
  int64_t seed = 0;
  // University-1652 layout: places per split (ids are 4-digit, drawn from 0000..1651).
  int train_places = 4;
  int test_places = 3;
  int distractor_places = 2;  // gallery-only test places, as the real gallery's 250
  // SUES-200 layout: scenes 0001..N, a seeded `train_fraction` of them for training.
  int scenes = 10;
  double train_fraction = 0.6;
  // Drone views.
  int drone_size = 96;
  double fov_deg = 50;
  std::vector<double> altitudes_m{110, 85};             // University-1652: one orbit per altitude
  std::vector<double> pitches_deg{55, 45};              // depression of the optical axis per orbit
  int azimuth_steps = 3;                                // views per orbit
  std::vector<int> sues_altitudes{150, 200, 250, 300};  // SUES-200 folder names
  double sues_altitude_scale = 0.4;                     // metres flown per unit of the folder name
  double sues_pitch_deg = 60;
  int supersample = 2;
  // What a benchmark does not give (issue 32): each place's orbit starts at its own random
  // heading (no image index points north), and flies its altitudes times a factor of its own
  // (exp of a normal draw with this standard deviation: the error of an altitude guess).
  bool random_heading = false;
  double altitude_jitter = 0.0;
  // The flight log a real flight keeps: <image>.json beside each UAV image with the camera's
  // recorded heading `yaw_deg` (counter-clockwise from east, as the perspective fallback reads
  // it), off by a compass error drawn per view with this standard deviation (deg). Negative:
  // no flight log (University-1652 and SUES-200 ship none).
  double flight_log_compass_error_deg = -1;
  // What stage 1's default source (render-dataset --source reconstructed) makes of the known
  // cameras: a reconstruction's own frame and pose errors.
  ReconstructionSimOptions reconstruction;
  // Satellite.
  int satellite_size = 64;
  double satellite_extent_m = 100;
  // World.
  SceneOptions scene;
  Light drone_light;
  Light satellite_light;
  Appearance appearance;
  bool write_cloud = true;
  double cloud_spacing_m = 0.5;
  int jpeg_quality = 95;
  int jobs = 0;  // 0: every core

  template <class V>
  void visit(V& v) {
    v("format", format, "university1652 or sues200");
    v("seed", seed, "world seed: the same seed gives byte-identical files");
    v("train_places", train_places, "University-1652: training places");
    v("test_places", test_places, "University-1652: test places with queries");
    v("distractor_places", distractor_places, "University-1652: gallery-only test places");
    v("scenes", scenes, "SUES-200: number of scenes");
    v("train_fraction", train_fraction, "SUES-200: fraction of scenes used for training");
    v("drone_size", drone_size, "drone image width and height (px)");
    v("fov_deg", fov_deg, "drone camera horizontal field of view (deg)");
    v("altitudes_m", altitudes_m, "University-1652: altitude of each orbit (m)");
    v("pitches_deg", pitches_deg, "University-1652: camera pitch below the horizon for each orbit (deg)");
    v("azimuth_steps", azimuth_steps, "views per orbit (evenly spaced azimuths)");
    v("sues_altitudes", sues_altitudes, "SUES-200: altitude folder names");
    v("sues_altitude_scale", sues_altitude_scale, "SUES-200: metres flown per unit of the folder name");
    v("sues_pitch_deg", sues_pitch_deg, "SUES-200: camera pitch below the horizon (deg)");
    v("supersample", supersample, "rays per pixel along each axis (anti-aliasing)");
    v("random_heading", random_heading, "each place's orbit starts at a random heading of its own");
    v("altitude_jitter", altitude_jitter,
      "standard deviation of the log of each place's altitude factor (0: every place flies the nominal altitudes)");
    v("flight_log_compass_error_deg", flight_log_compass_error_deg,
      "write <image>.json flight logs with the recorded yaw_deg, off by this compass error (deg); negative: none");
    v("reconstruction", reconstruction,
      "the simulated reconstruction stage 1 reads by default (frame and pose errors)");
    v("satellite_size", satellite_size, "satellite image width and height (px)");
    v("satellite_extent_m", satellite_extent_m, "ground side covered by the satellite image (m)");
    v("scene", scene, "procedural scene settings");
    v("drone_light", drone_light, "sun of the drone flights");
    v("satellite_light", satellite_light, "sun of the satellite acquisition");
    v("appearance", appearance, "appearance shift of the satellite images");
    v("write_cloud", write_cloud, "write each scene's coloured point cloud (PLY)");
    v("cloud_spacing_m", cloud_spacing_m, "point spacing of the written clouds (m)");
    v("jpeg_quality", jpeg_quality, "JPEG quality of the drone images (and University-1652 satellites)");
    v("jobs", jobs, "worker threads (0: every core)");
  }
  void validate() const;
};

struct SynthSummary {
  int places = 0;
  int drone_images = 0;
  int satellite_images = 0;
  double seconds = 0;
};

// Writes the world under `out` (which must not hold another world's files).
SynthSummary write_world(const SynthOptions& opts, const std::string& out);

// Drone cameras of one place: University-1652 orbits, or one SUES-200 altitude.
// `seed` (the place's, place_seed()) draws the place's heading and altitude factor (random_heading, altitude_jitter).
std::vector<PinholeCamera> university_cameras(const SynthOptions& opts, const Scene& scene, uint64_t seed = 0);
std::vector<PinholeCamera> sues_cameras(const SynthOptions& opts, const Scene& scene, int altitude_name,
                                        uint64_t seed = 0);

// A place's flight: its orbit's starting heading (rad) and its altitude factor.
struct PlaceFlight {
  double heading = 0;
  double altitude_factor = 1;
};
PlaceFlight place_flight(const SynthOptions& opts, uint64_t seed);

// The options a world at `root` was written with (its manifest); FormatError names the file.
SynthOptions recorded_options(const std::string& root);

// The seed of one place's scene (and of its satellite's noise).
uint64_t place_seed(int64_t world_seed, const std::string& id);

// Ids of each split, as written (sorted).
struct WorldIds {
  std::vector<std::string> train, test, distractors;  // SUES-200: distractors stay empty
};
WorldIds world_ids(const SynthOptions& opts);

}  // namespace dul::synth
