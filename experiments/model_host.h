// What the method's own hooks (validation) see of the trainer beyond TrainerHost.
#pragma once

#include "core/train/hook.h"
#include "datasets/cross_view_dataset.h"
#include "modules/model.h"

namespace dul {

class ModelTrainerHost : public TrainerHost {
 public:
  virtual DiffusionUavLoc& model() = 0;
  virtual CrossViewDataset& dataset() = 0;
};

}  // namespace dul
