// The field's standard cross-view retrieval model, as the method's baseline (Sample4Geo's
// recipe on this project's parts): one encoder shared by the UAV image and the satellite image
// (the model's ResNet-18, from the same start as the method's prompt encoder), global average
// pooling, L2-normalised; trained by the symmetric InfoNCE loss with label smoothing and a
// learned temperature over the batch's pairs (two pairs of one place are both positives), on the
// same training pairs and augmentations as the method. No visual prompt, no priors, no VAE: what
// a user would pick instead of the method (docs/demo-findings.md).
#pragma once

#include <memory>
#include <string>

#include "core/train/task.h"
#include "experiments/experiment_config.h"
#include "retrieval/descriptors.h"

namespace dul {

// The task of `dul train` for a config with `task: contrastive` (cfg must outlive it).
std::unique_ptr<TrainTask> make_contrastive_task(const ExperimentConfig& cfg);

// The trained encoder of a finished run (its last checkpoint), as a describer: the pooled,
// normalised feature of the UAV image and of the satellite.
std::unique_ptr<Describer> load_contrastive_describer(const ExperimentConfig& cfg, const std::string& run_dir);

}  // namespace dul
