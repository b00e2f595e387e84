// What both stand-in pre-trainings (experiments/stand_in_weights.h) share: their loop setup
// (Adam and the ramp_cosine schedule from the registries, checkpoints for resume, the logger
// and TensorBoard hooks), the reuse check of a finished file, and image helpers.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <nlohmann/json.hpp>

#include "core/runtime/rng.h"
#include "core/train/loop.h"
#include "datasets/cross_view_dataset.h"
#include "datasets/sample_reader.h"

namespace dul {

// The sidecar of a finished file trained with `settings`, or null (absent, unreadable, or made
// with other settings: then it is trained again).
nlohmann::json finished_stand_in(const std::string& weights, const std::string& info, const nlohmann::json& settings);

// The loop of a stand-in: `steps` steps of Adam at `lr` under ramp_cosine (20 ramp steps), no
// clipping, in the fixed run folder `run_dir`, which resumes from its last checkpoint when it
// was made with the same `settings` and starts afresh otherwise.
LoopSetup stand_in_loop(int64_t steps, double lr, const std::string& device, const std::string& run_dir,
                        const nlohmann::json& settings);
// Runs it; a stop by signal throws (the checkpoint is kept: the same command resumes).
void run_stand_in(TrainTask& task, const LoopSetup& setup);

// Means of the first and the last tenth of a loss curve.
std::pair<double, double> curve_ends(const std::vector<double>& v);

// Every parameter and buffer of `m` under its own name (what load_weights reads back).
void save_module(torch::nn::Module& m, const std::string& path, const std::string& producer);

// [B, C, H, W] resized (bilinear) to size x size.
torch::Tensor resized(const torch::Tensor& x, int64_t size);

// The eight flips and rotations of a batch [B, C, H, W]: [8 B, C, H, W], variant-major.
torch::Tensor dihedral_variants(const torch::Tensor& x);

// A random stream's and a torch generator's position as JSON, and back.
nlohmann::json rng_to_json(const Rng& r);
void rng_from_json(const nlohmann::json& j, Rng& r);
nlohmann::json generator_to_json(const at::Generator& g);
void generator_from_json(const nlohmann::json& j, at::Generator& g);

}  // namespace dul
