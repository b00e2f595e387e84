// A procedural 2.5D city block around one place (its target building): a height field with a
// top-surface label, albedo and normal per cell. Roads, grass, soil, plazas and water lie on the
// ground; buildings (box, L and U footprints; flat or gable roofs) and trees (domes) rise from it.
// Roof and facade styles come from palettes shared by every place of a world, so a place is told
// apart by its layout, not by one colour.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/config/fields.h"

namespace dul::synth {

// Semantic classes of the synthetic world (also the label ids written to disk).
enum Label : uint8_t { kGround = 0, kRoad = 1, kWall = 2, kRoof = 3, kTree = 4, kWater = 5, kVoid = 255 };
const char* label_name(uint8_t label);

struct SceneOptions {
  double extent_m = 160.0;  // side of the detailed square area, centred on the target building
  double cell_m = 0.25;     // height-field resolution
  int min_buildings = 4;    // besides the target
  int max_buildings = 9;
  double tree_density = 0.6;        // trees per 100 m^2 of free ground, before rejection
  double water_probability = 0.35;  // chance of a pond or a river
  double plaza_probability = 0.5;   // chance of a paved plaza around the target
  int roof_styles = 6;              // palette sizes, shared by every place of a world
  int facade_styles = 5;

  template <class V>
  void visit(V& v) {
    v("extent_m", extent_m, "side of the detailed area around the target building (m)");
    v("cell_m", cell_m, "height-field cell size (m)");
    v("min_buildings", min_buildings, "fewest buildings besides the target");
    v("max_buildings", max_buildings, "most buildings besides the target");
    v("tree_density", tree_density, "tree candidates per 100 m^2 of free ground");
    v("water_probability", water_probability, "chance that a place has a pond or a river");
    v("plaza_probability", plaza_probability, "chance of a paved plaza around the target");
    v("roof_styles", roof_styles, "roof styles in the world's shared palette");
    v("facade_styles", facade_styles, "facade styles in the world's shared palette");
  }
  void validate() const;
};

enum class Footprint { Box, L, U };
enum class Roof { Flat, Gable };

struct Building {
  Footprint shape = Footprint::Box;
  Roof roof = Roof::Flat;
  double cx = 0, cy = 0;           // centre (m)
  double angle = 0;                // rotation of the local frame (rad)
  double half_a = 10, half_b = 8;  // half extents along the local axes (m)
  double height = 15;              // eave height (m)
  double ridge = 0;                // extra ridge height of a gable roof (m)
  int roof_style = 0, facade_style = 0;
};

struct RoofStyle {
  cv::Vec3f color;
  int pattern = 0;  // 0 plain, 1 stripes, 2 tiles, 3 panels, 4 gravel
  float scale = 1;
};

struct FacadeStyle {
  cv::Vec3f wall, window;
  float window_spacing = 3.0f, floor_height = 3.2f;
};

struct Palette {
  std::vector<RoofStyle> roofs;
  std::vector<FacadeStyle> facades;
};

// The palette of a world: a function of the world seed only.
Palette make_palette(const SceneOptions& opts, uint64_t world_seed);

struct Scene {
  int n = 0;  // cells per side
  double cell = 0.25;
  double extent = 160;
  uint64_t seed = 0;
  std::vector<float> height;        // m above the ground plane z = 0
  std::vector<uint8_t> label;       // Label of the top surface
  std::vector<cv::Vec3f> albedo;    // linear RGB in [0, 1]
  std::vector<cv::Vec3f> normal;    // unit normal of the top surface
  std::vector<int16_t> owner;       // building index, or -1
  std::vector<Building> buildings;  // buildings[0] is the target
  Palette palette;
  float max_height = 0;

  size_t idx(int i, int j) const { return static_cast<size_t>(j) * n + i; }  // i along x, j along y
  bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < n && j < n; }
  // Albedo and label of the ground outside the detailed area (procedural, unbounded).
  cv::Vec3f far_albedo(double x, double y, uint8_t* label) const;
  // Facade colour of building `b` at position s along the wall and height z.
  cv::Vec3f facade(int b, double s, double z) const;
};

Scene generate_scene(const SceneOptions& opts, const Palette& palette, uint64_t seed);

// Deterministic hashing and value noise used by the generator and the renderer.
uint64_t mix_seed(uint64_t a, uint64_t b);
float value_noise(double x, double y, uint64_t seed);           // in [0, 1], lattice spacing 1
float fbm(double x, double y, uint64_t seed, int octaves = 3);  // in [0, 1]

}  // namespace dul::synth
