// What a cross-view dataset lists: drone images (with their visual prompt and priors) and
// satellite images, each with its integer label (the place id), for training and evaluation.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/prior_kinds.h"

namespace dul {

struct DroneItem {
  std::string image;                  // absolute or root-relative path as scanned
  std::string rel;                    // path relative to the dataset root
  std::string place;                  // folder name, e.g. "0839"
  int64_t label = -1;                 // integer value of the place folder
  int altitude = 0;                   // SUES-200 altitude folder (150, 200, ...); 0 otherwise
  std::string prompt;                 // visual prompt (orthophoto) path, "" when none
  std::string text_key;               // text-prompt ablation: the tokens' name, "" otherwise
  std::array<std::string, 3> priors;  // edge, semantic, depth paths ("" when none)
};

struct SatelliteItem {
  std::string image;
  std::string rel;
  std::string place;
  int64_t label = -1;
};

// One evaluation setting (one altitude for SUES-200): both directions are scored from it.
struct EvalSet {
  std::string name;  // "" for University-1652, "150" .. "300" for SUES-200
  std::vector<DroneItem> query_drone, gallery_drone;
  std::vector<SatelliteItem> query_satellite, gallery_satellite;
};

struct TrainPair {
  size_t drone = 0;      // index into train_drone()
  size_t satellite = 0;  // index into train_satellite()
};

}  // namespace dul
