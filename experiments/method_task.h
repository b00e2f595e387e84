// The DiffusionUavLoc method as a task of the generic loop (core/train/loop.h): the dataset and
// its loader, the model, the loss terms and their combiner, and one training step:
//
//   forward_train(uav, prompt, priors, satellite) -> make_loss_inputs -> each term;
//   total = sum of weight x term over the terms outside the combiner + combiner(the others)
//
// Determinism: the data order is a function of (seed, epoch), each sample's augmentation of
// (seed, epoch, index), and each step's noise and t of (seed, step, index), so a resumed run
// repeats the uninterrupted one bit for bit.
#pragma once

#include <memory>

#include "core/train/task.h"
#include "experiments/experiment_config.h"

namespace dul {

// The task of `dul train` for `cfg` (which must outlive it).
std::unique_ptr<TrainTask> make_method_task(const ExperimentConfig& cfg);

}  // namespace dul
