// What the method's own hooks (validation) see of the task that trains: the model and the
// dataset. A hook finds it by casting the loop's task to this interface.
#pragma once

#include "datasets/cross_view_dataset.h"
#include "modules/model.h"

namespace dul {

class ModelTask {
 public:
  virtual ~ModelTask() = default;
  virtual DiffusionUavLoc& model() = 0;
  virtual CrossViewDataset& dataset() = 0;
};

}  // namespace dul
