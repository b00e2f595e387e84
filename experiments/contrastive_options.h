// The `contrastive:` section: the field's standard retrieval model as a baseline of the method
// (Sample4Geo's recipe, experiments/contrastive_task.h), trained by `dul train` on a config whose
// `task:` is `contrastive` (configs/demo/contrastive.yaml).
#pragma once

#include "core/config/fields.h"

namespace dul {

struct ContrastiveOptions {
  double label_smoothing = 0.1;  // Sample4Geo's
  double temperature = 0.07;     // the logit scale's start, 1 / temperature; it is learned

  template <class V>
  void visit(V& v) {
    v("label_smoothing", label_smoothing, "label smoothing of both directions' cross-entropy");
    v("temperature", temperature, "start of the learned softmax temperature (logit scale 1 / temperature)");
  }
  void validate() const {
    require(label_smoothing >= 0 && label_smoothing < 1, "label_smoothing", "must lie in [0, 1), got {}",
            label_smoothing);
    require(temperature > 0 && temperature <= 10, "temperature", "must lie in (0, 10], got {}", temperature);
  }
};

// What `dul train` trains: the method, or the contrastive baseline.
enum class TaskKind { Method, Contrastive };
inline const EnumTable<TaskKind>& enum_table(TaskKind) {
  static const EnumTable<TaskKind> t = {{"method", TaskKind::Method}, {"contrastive", TaskKind::Contrastive}};
  return t;
}

}  // namespace dul
