// A reconstruction's prompt lies in a frame of its own: turned against its north-up satellite by
// an angle nobody recorded. To train a model that predicts the satellite in the prompt's frame,
// each training pair's satellite is turned into its prompt's frame first, by the best of several
// turns of the satellite against the prompt (the pixels' cosine at 24 px, each image minus its
// mean colour, over the disc both cover at every turn). It uses only what real training data has:
// the prompt and the satellite of the same place (docs/stage1.md, "Training in the prompt's frame").
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/items.h"

namespace dul {

// The turn (deg, counter-clockwise: datasets/image_turns.h's) that brings `satellite` into `prompt`'s
// frame, among `turns` evenly spaced ones; `score` (optional) gets its cosine.
double register_satellite_to_prompt(const cv::Mat& prompt, const cv::Mat& satellite, int turns,
                                    double* score = nullptr);

// Per prompt path: the turn of its place's satellite (matched by label), for every drone item
// with a prompt. Items without a satellite are left out.
std::map<std::string, double> register_satellites_to_prompts(const std::vector<DroneItem>& drones,
                                                             const std::vector<SatelliteItem>& satellites, int turns,
                                                             int jobs);

}  // namespace dul
