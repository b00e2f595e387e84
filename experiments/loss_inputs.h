// The one place where a training step's model outputs and batch become the losses' inputs: each
// field is set by name, so adding an output or reordering LossInputs cannot silently swap two
// tensors (an aggregate initialiser by position would still compile).
#pragma once

#include <c10/core/Device.h>

#include "datasets/sample_reader.h"
#include "losses/loss.h"
#include "modules/model.h"

namespace dul {

// The predictions in float32 (under autocast they may be half), the batch's tensors on `device`.
LossInputs make_loss_inputs(const TrainOutputs& out, const TrainBatch& batch, const c10::Device& device);

}  // namespace dul
